#!/usr/bin/env python3
"""The tilt part of the size and rate study: a markdown table (stdout) of the ensembles of
tilt_rate_study.sh. usage: tilt_rate_table.py ENSEMBLE_DIR...
Each ENSEMBLE_DIR is an ensemble folder (ensemble.json); its scene file gives the size, and the
runs' parameters.prm the tilt rate."""
import json, os, re, sys

keys = [('first_crossing_deg', 'first crossing of I = 1e-3 [deg]', '%.2f'),
        ('transition_angle_deg', 'transition, 1° window [deg]', '%.2f'),
        ('quasi_static_inertial_to_20deg', 'largest 1° median of I below 20°', '%.1e'),
        ('porosity_phi80_start', 'φ80 before the tilt', '%.4f'),
        ('porosity_phi80_end', 'φ80 at 40°', '%.4f'),
        ('wall_seconds', 'wall s per run', '%.0f')]
rows = []
for d in sys.argv[1:]:
    j = json.load(open(os.path.join(d, 'ensemble.json')))
    prm = open(os.path.join(j['runs'][0]['folder'], 'parameters.prm')).read()
    grains = int(re.search(r'set Number of grains\s*=\s*(\d+)', prm).group(1))
    rate = float(re.search(r'set Tilt rate\s*=\s*([0-9.eE+-]+)', prm).group(1))
    rows.append((grains, -rate, j['stats'], len(j['runs']), d))
rows.sort()
print('| grains | tilt rate [deg/s] (× thesis) | seeds | ' + ' | '.join(k[1] for k in keys) + ' |')
print('|' + '---|' * (3 + len(keys)))
for n, r, st, seeds, d in rows:
    cells = []
    for k, _, f in keys:
        s = st.get(k)
        cells.append('—' if s is None else (f % s['mean']) + ' ± ' + (f % s['std']))
    print(f'| {n:,} | {-r:g} ({-r / 0.5:g}×) | {seeds} | ' + ' | '.join(cells) + ' |')
