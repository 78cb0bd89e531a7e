#!/bin/bash
# The biaxial size and rate study (issue 17, item 6; docs/reproduction.md): 4 seeds per point,
# meso-analysis on, two runs at a time. usage: size_rate_study.sh MESOGRAN OUT
# Each point is an ensemble folder OUT/n<grains>_r<rate>; a finished point is skipped, so the
# script continues an interrupted study.
set -euo pipefail
B=$1; S=$2; mkdir -p "$S"
for pt in "800 0.1" "800 0.03" "800 0.01" "3200 0.1" "3200 0.03" "3200 0.01" "12800 0.1"; do
  set -- $pt; n=$1; rate=$2; d=$S/n${n}_r${rate}
  [ -f "$d/ensemble.json" ] && continue
  start=$(date +%s)
  "$B" ensemble --type biaxial --seeds 4 --jobs 2 --out "$d" ${RESUME:+--resume} \
    --set "Sample/Number of grains=$n" --set "Loading/Axial strain rate=$rate" \
    --set "Output/Plots=false" > "$d.log" 2>&1
  echo "$n $rate $(( $(date +%s) - start )) s" >> "$S/walltimes.txt"
done
