#!/usr/bin/env python3
"""The size and rate study's table (markdown, stdout) and figure from the ensembles of
size_rate_study.sh. usage: size_rate_table.py STUDY_DIR FIGURE_STEM
Writes FIGURE_STEM.csv (one row per point, mean and standard deviation over the seeds) and
FIGURE_STEM.png (gnuplot)."""
import glob, json, os, re, subprocess, sys

study, stem = sys.argv[1], sys.argv[2]
keys = [('peak_stress_ratio', 'peak q/p', '%.3f'), ('axial_strain_at_peak', 'ε_a at peak', '%.4f'),
        ('critical_stress_ratio', 'critical q/p', '%.3f'), ('critical_porosity', 'critical φ', '%.4f'),
        ('meso/reference_grain_kinetic_energy', 'E_c per grain at critical state [J]', '%.2e'),
        ('meso/events', 'events (Table 4.4)', '%.1f'), ('prepared_porosity', 'prepared φ', '%.4f'),
        ('wall_seconds', 'wall s per run', '%.0f')]
rows = []
for d in glob.glob(os.path.join(study, 'n*_r*', 'ensemble.json')):
    m = re.search(r'n(\d+)_r([0-9.]+)', d)
    rows.append((int(m.group(1)), -float(m.group(2)), json.load(open(d))['stats']))
rows.sort()
print('| grains | rate [1/s] (× thesis) | ' + ' | '.join(k[1] for k in keys) + ' |')
print('|' + '---|' * (2 + len(keys)))
csv = ['grains,rate,' + ','.join(f'{k[0].replace("/", "_")}_mean,{k[0].replace("/", "_")}_std' for k in keys)]
for n, r, st in rows:
    r = -r
    cells, vals = [], []
    for k, _, f in keys:
        s = st.get(k)
        cells.append('—' if s is None else (f % s['mean']) + ' ± ' + (f % s['std']))
        vals += ['nan', 'nan'] if s is None else [repr(s['mean']), repr(s['std'])]
    print(f'| {n:,} | {r:g} ({r / 0.01:g}×) | ' + ' | '.join(cells) + ' |')
    csv.append(f'{n},{r},' + ','.join(vals))
open(stem + '.csv', 'w').write('\n'.join(csv) + '\n')
col = {name: i + 1 for i, name in enumerate(csv[0].split(','))}
plots = []
for title, key, log in [('peak q/p', 'peak_stress_ratio', False),
                        ('critical porosity', 'critical_porosity', False),
                        ('E_c per grain at critical state [J]', 'meso_reference_grain_kinetic_energy', True)]:
    m, s = col[key + '_mean'], col[key + '_std']
    series = ', '.join(f"'{stem}.csv' every ::1 using 1:(${col['rate']}=={r} ? ${m} : NaN):{s} "
                       f"with yerrorlines lw 2 title '{r:g} /s ({r / 0.01:g}x)'" for r in (0.1, 0.03, 0.01))
    plots.append(f"set title '{title}'\n{'set logscale y' if log else 'unset logscale y'}\nplot {series}\n")
gp = (f"set datafile separator ','\nset terminal pngcairo size 1500,450 noenhanced\n"
      f"set output '{stem}.png'\nset multiplot layout 1,3 title 'Biaxial (small default scene) "
      f"over 4 seeds: mean and standard deviation against grains and axial strain rate'\n"
      f"set logscale x\nset xlabel 'grains'\nset grid\nset key bottom right\n" + ''.join(plots) +
      "unset multiplot\n")
subprocess.run(['gnuplot'], input=gp, text=True, check=True)
