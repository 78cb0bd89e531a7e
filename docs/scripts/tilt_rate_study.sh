#!/bin/bash
# The tilt part of the size and rate study (issue 17, item 6; docs/reproduction.md): pbc dense
# physics at 1,250 grains (tilt_pbc_small.prm) and 5,000 grains (tilt_pbc_dense.prm, the thesis
# size) tilted at 10x, 3x and 1x the thesis's 0.5 deg/s; 4 seeds per point, meso-analysis off.
# usage: tilt_rate_study.sh MESOGRAN SCENES OUT [POINT...]   (POINT: small_5, dense_1.5, ...)
# Each point is an ensemble folder OUT/<size>_r<rate>; a finished point is skipped and an
# interrupted one continued (--resume), so the script picks up where a session stopped.
# JOBS (default 1): runs at once.
set -euo pipefail
B=$1; SC=$2; S=$3; shift 3; mkdir -p "$S"
points=("$@"); [ ${#points[@]} -eq 0 ] && points=(small_5 small_1.5 small_0.5 dense_5 dense_1.5 dense_0.5)
for pt in "${points[@]}"; do
  size=${pt%_*}; rate=${pt#*_}; d=$S/${size}_r${rate}
  [ -f "$d/ensemble.json" ] && grep -q '"complete": true' "$d/ensemble.json" && continue
  resume=(); [ -d "$d" ] && resume=(--resume)
  start=$(date +%s)
  "$B" ensemble "$SC/tilt_pbc_$size.prm" --type tilt --seeds 4 --jobs "${JOBS:-1}" --out "$d" \
    "${resume[@]}" --set "Tilt/Tilt rate=$rate" --set "Meso analysis/Enabled=false" \
    --set "Output/Plots=false" >> "$d.log" 2>&1
  echo "$size $rate $(( $(date +%s) - start )) s" >> "$S/walltimes.txt"
done
