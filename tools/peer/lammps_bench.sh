#!/usr/bin/env bash
# Speed of mesogran against LAMMPS (Debian package lammps, pair gran/hooke/history, 2D) on the
# same prepared packing, one core each, run back to back and alternated ROUNDS times (best of
# each kept: a shared machine drifts).
#
#   tools/peer/lammps_bench.sh [MESOGRAN] [GRAINS] [STEPS] [ROUNDS]
#
# Prints both rates in particle-steps per second and their ratio. The packing is prepared once
# and cached in $TMPDIR/mesogran_lammps_<GRAINS>.h5.
set -euo pipefail
bin=${1:-build/apps/mesogran}
grains=${2:-20000}
steps=${3:-2000}
rounds=${4:-3}
command -v lmp >/dev/null || { echo "lmp not found: apt-get install lammps" >&2; exit 2; }
tmp=${TMPDIR:-/tmp}
sample=$tmp/mesogran_lammps_$grains.h5
work=$(mktemp -d "$tmp/lammps_bench.XXXXXX")
trap 'rm -rf "$work"' EXIT
best_m=0 best_l=0
for r in $(seq 1 "$rounds"); do
  lmpdir=""
  [ "$r" = 1 ] && lmpdir="--lammps $work/lmp"
  # shellcheck disable=SC2086
  m=$(OMP_NUM_THREADS=1 "$bin" bench --grains "$grains" --steps "$steps" --threads 1 --json \
        --sample "$sample" $lmpdir | sed -n 's/.*"particle_steps_per_second": \([0-9.e+]*\).*/\1/p')
  loop=$(cd "$work/lmp" && OMP_NUM_THREADS=1 lmp -in in.bench -log none -screen none -echo none \
           -log log.lammps >/dev/null && grep "Loop time" log.lammps | tail -1)
  secs=$(echo "$loop" | awk '{print $4}')
  l=$(awk -v n="$grains" -v s="$steps" -v t="$secs" 'BEGIN{printf "%.6g", n*s/t}')
  echo "round $r: mesogran $m, LAMMPS $l particle-steps/s"
  best_m=$(awk -v a="$best_m" -v b="$m" 'BEGIN{print (b>a)?b:a}')
  best_l=$(awk -v a="$best_l" -v b="$l" 'BEGIN{print (b>a)?b:a}')
done
awk -v m="$best_m" -v l="$best_l" -v n="$grains" 'BEGIN{
  printf "best of each: mesogran %.3g, LAMMPS %.3g particle-steps/s at %d grains: %.2f x\n", m, l, n, m/l}'
