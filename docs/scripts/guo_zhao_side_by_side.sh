#!/bin/sh
# Guo & Zhao's FEMxDEM and mesogran on the same biaxial problem, back to back in one run, and
# their per-step times side by side (issue 19 item 6). Both on NP processes, NX x NY elements,
# STEPS steps of 0.1 % axial strain, their Newton criterion |du|/|u| < 1e-2, 400-grain REVs.
# Theirs: docs/scripts/guo_zhao_femxdem.sh (their own driver; its overheads are named there).
# Ours: scenes/multiscale_biaxial_guo_zhao.prm with the mesh and the end set from the same
# variables, as shipped and without what theirs does not compute (the meso analysis and the
# envelope). Prints: step, their s (solves), our s (iterations), ratio, for both; then the totals.
# Usage: NX=2 NY=4 STEPS=5 NP=2 docs/scripts/guo_zhao_side_by_side.sh MESOGRAN WORKDIR
set -eu
bin=${1:?usage: guo_zhao_side_by_side.sh MESOGRAN WORKDIR}
work=${2:?usage: guo_zhao_side_by_side.sh MESOGRAN WORKDIR}
NX=${NX:-2} NY=${NY:-4} STEPS=${STEPS:-5} NP=${NP:-2}
export NX NY STEPS NP
here=$(cd "$(dirname "$0")" && pwd)
[ -e "$work" ] && { echo "guo_zhao_side_by_side.sh: $work exists; give a new folder" >&2; exit 2; }
mkdir -p "$work"
"$here/guo_zhao_femxdem.sh" "$work/guo_zhao" > "$work/guo_zhao.log" 2>&1
end=$(awk -v n="$STEPS" 'BEGIN { print n * 0.001 }')
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
mpirun -n "$NP" "$bin" multiscale "$here/../../scenes/multiscale_biaxial_guo_zhao.prm" \
  --set "Geometry/Cells x=$NX" --set "Geometry/Cells y=$NY" --set "Loading/End=$end" \
  --set "Output/Field interval=0" --set "Output/Plots=false" --out "$work/mesogran" \
  > "$work/mesogran.log" 2>&1
# ... and again with what theirs does not compute left out: the meso analysis and the envelope.
mpirun -n "$NP" "$bin" multiscale "$here/../../scenes/multiscale_biaxial_guo_zhao.prm" \
  --set "Geometry/Cells x=$NX" --set "Geometry/Cells y=$NY" --set "Loading/End=$end" \
  --set "Output/Field interval=0" --set "Output/Plots=false" \
  --set "Meso analysis/Enabled=false" --set "REV/Envelope=false" --out "$work/mesogran_bare" \
  > "$work/mesogran_bare.log" 2>&1
/usr/bin/python3 - "$work" <<'PY'
import csv, re, sys
work = sys.argv[1]
theirs, solves, n = [], [], 0
for line in open(work + "/guo_zhao.log"):
    if re.match(r"(Not c|C)onver", line): n += 1
    if line.startswith("GZSTEP"):
        f = line.split(); theirs.append((float(f[2]), float(f[4]) / float(f[5]))); solves.append(n); n = 0
ours = list(csv.DictReader(open(work + "/mesogran/timeseries.csv")))
bare = list(csv.DictReader(open(work + "/mesogran_bare/timeseries.csv")))
print("step  theirs_s (solves)  sigma_yy_kPa | ours_s (iterations)  sigma_yy_kPa | speed-up"
      " | without meso analysis and envelope: s (iterations) speed-up")
tt = to = tb = 0
for k, (t, o, b) in enumerate(zip(theirs, ours, bare)):
    s, sb = float(o["step_seconds"]), float(b["step_seconds"]); tt += t[0]; to += s; tb += sb
    print("%4d  %8.2f (%d)  %9.1f | %8.3f (%s)  %9.1f | %5.1fx | %8.3f (%s) %5.1fx" % (
          k + 1, t[0], solves[k], t[1] / 1e3, s, o["iterations"], float(o["sigma_yy"]) / 1e3,
          t[0] / s, sb, b["iterations"], t[0] / sb))
print("total %8.2f s | %8.3f s | %5.1fx | %8.3f s %5.1fx" % (
      tt, to, tt / to if to > 0 else float("nan"), tb, tt / tb if tb > 0 else float("nan")))
PY
