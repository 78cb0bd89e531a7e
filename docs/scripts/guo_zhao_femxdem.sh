#!/bin/sh
# Runs Guo & Zhao's FEMxDEM biaxial example (yade's examples/FEMxDEM/biaxialSmooth.py, Debian's
# yade 2023.02a + python3-escript 5.6) on NX x NY elements for STEPS load steps of 0.1 % axial
# strain with NP pool processes, and prints one line per step:
#   GZSTEP step  wall_s  solve_s  top_force_y[N/m]  top_length[m]
# Their script is copied and changed only where said: mesh size, step count and pool size from
# the environment, Python 3's open() for file() (also for their saveGauss.py), the per-step timing line, and no VTK output
# (their Gauss-point strains and stresses are still written to result/gauss/).
# Usage: NX=2 NY=4 STEPS=40 NP=2 docs/scripts/guo_zhao_femxdem.sh WORKDIR
# Needs: apt-get install yade python3-escript (not needed by mesogran's build or tests).
set -eu
work=${1:?usage: guo_zhao_femxdem.sh WORKDIR}
[ -e "$work" ] && { echo "guo_zhao_femxdem.sh: $work exists; give a new folder" >&2; exit 2; }
src=/usr/share/doc/yade/examples/FEMxDEM
py=/usr/lib/x86_64-linux-gnu/yade-double/py/yade/FEMxDEM
mkdir -p "$work"
cd "$work"
ln -s /usr/bin/yade-double yadeimport.py
cp "$src/prepareRVE.py" .
sed -e "s/^nx = 8/nx = int(os.environ.get('NX', 8))/" \
    -e "s/^ny = 16/ny = int(os.environ.get('NY', 16))/" \
    -e "s/^nump = 16/nump = int(os.environ.get('NP', 2))/" \
    -e "s/^fout = file(/fout = open(/" \
    -e "s/^while t < 100:.*/while t < int(os.environ.get('STEPS', 100)):/" \
    -e "s/^\tdu = prob.solve(iter_max=100).*/\tstep_start = time.time()\n\tdu = prob.solve(iter_max=100)\n\tsolve_s = time.time() - step_start/" \
    -e "s/^\tsaveVTK(/\tpass  # saveVTK(/" \
    -e "s|^\tfout.write(str(t \* vel / ly).*|&\n\tfout.flush()\n\tprint('GZSTEP %d %.3f %.3f %.6e %.6e' % (t, time.time() - step_start, solve_s, forceTop[1], lengthTop), flush=True)|" \
    "$src/biaxialSmooth.py" > biaxialSmooth.py
sed -i "1i import os, builtins\nbuiltins.file = open  # their saveGauss.py is Python 2" biaxialSmooth.py
grep -q "GZSTEP" biaxialSmooth.py || { echo "guo_zhao_femxdem.sh: their script changed; patch failed" >&2; exit 1; }
yade-double -n -x prepareRVE.py > prepare.log 2>&1
[ -s 0.yade.gz ] || { echo "guo_zhao_femxdem.sh: prepareRVE.py wrote no 0.yade.gz (prepare.log)" >&2; exit 1; }
export PYTHONPATH="/usr/lib/python3-escript:$py:."
export LD_LIBRARY_PATH=/usr/lib/python3-escript/lib
start=$(date +%s.%N)
/usr/bin/python3 biaxialSmooth.py
echo "GZTOTAL $(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN { print b - a }') s"
