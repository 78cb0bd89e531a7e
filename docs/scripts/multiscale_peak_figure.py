#!/usr/bin/python3
"""docs/figures/multiscale_peak.png: the multiscale biaxial through its peak.
Left: q against the axial strain, the REV envelope (mean +- sd, and range) of the element tests
beside Guo & Zhao's run and ours, with the first macro and meso W2 <= 0 marked. Right: the area
where the normalised macro and Weber meso W2 are <= 0 along our runs.
Usage: multiscale_peak_figure.py ENVELOPE_CSV THEIRS_LOG OUT.png LABEL=RUN [LABEL=RUN ...]
(docs/multiscale.md, "Through the peak", has the commands of the runs.)"""
import csv, os, sys
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from rev_envelope import run_curve  # noqa: E402  (reads a Guo & Zhao log or a run)

env_csv, theirs, out = sys.argv[1:4]
runs = [a.split("=", 1) for a in sys.argv[4:]]
colours = ["tab:blue", "tab:red", "tab:green", "tab:purple", "tab:orange"]
env = list(csv.DictReader(open(env_csv)))
e = np.array([float(r["axial_strain"]) for r in env]) * 100
mean, sd = (np.array([float(r[k]) for r in env]) for k in ("q_mean_kPa", "q_sd_kPa"))
lo, hi = (np.array([float(r[k]) for r in env]) for k in ("q_min_kPa", "q_max_kPa"))

def ours(run):
    rows = list(csv.DictReader(open(run + "/timeseries.csv")))
    x = np.array([float(r["load"]) for r in rows]) * 100
    q = np.array([(float(r["sigma_xx"]) - float(r["sigma_yy"])) / 1e3 for r in rows])
    macro = np.array([float(r["W2_macro_negative_fraction"]) for r in rows])
    meso = np.array([float(r["W2_meso_weber_negative_fraction"]) for r in rows])
    return x, q, macro, meso

gx, gq = run_curve(theirs)
gx = 100 * gx

fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.2))
a.fill_between(e, lo, hi, color="0.9", label="REV envelope: range (8 samples)")
a.fill_between(e, mean - sd, mean + sd, color="0.75", label="REV envelope: mean ± sd")
a.plot(e, mean, color="0.4", lw=1)
a.plot(gx, gq, "k--", label="Guo & Zhao's code, 2 × 4 (one packing)")
for (name, run), c in zip(runs, colours):
    x, q, macro, meso = ours(run)
    a.plot(x, q, color=c, label=name)
    b.plot(x, 100 * macro, color=c, lw=1, label=name + ": macro W2 ≤ 0")
    b.plot(x, 100 * meso, color=c, lw=1, ls=":", label=name + ": Weber meso W2 ≤ 0")
    for frac, m in ((macro, "v"), (meso, "^")):
        k = np.argmax(frac > 0)
        if frac[k] > 0:
            a.plot(x[k], q[k], m, color=c, ms=8, mfc="none")
    a.plot(x[np.argmax(q)], q.max(), "o", color=c, ms=6)
a.set_xlabel("axial strain (%)"); a.set_ylabel("q = σxx − σyy (kPa)")
a.set_title("q: ▽ first macro W2 ≤ 0, △ first meso W2 ≤ 0, ● peak", fontsize=9)
a.set_xlim(0, 4.6); a.legend(fontsize=7, loc="lower right")
b.set_xlabel("axial strain (%)"); b.set_ylabel("area with W2 ≤ 0 (%)")
b.set_xlim(0, 4.6); b.legend(fontsize=6, loc="upper left")
fig.tight_layout(); fig.savefig(out, dpi=130)
