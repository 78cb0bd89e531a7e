#!/usr/bin/python3
"""q = sigma_xx - sigma_yy (kPa) of biaxial runs side by side at given axial strains (linear
interpolation on the load), each run's peak, and the REV envelope carried by the first run
(timeseries.csv's envelope_q and envelope_q_sd), with each run's distance from it in sd.
A run is a multiscale folder or a Guo & Zhao log with GZSTEP lines (docs/scripts/
guo_zhao_femxdem.sh). Usage: kinematics_table.py LABEL=RUN [LABEL=RUN ...]
(docs/multiscale.md, "Updated Lagrangian", has the commands of the runs.)"""
import csv, os, sys
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from rev_envelope import run_curve  # (strain, q) of a folder or a Guo & Zhao log

def curve(path):
    """(axial strain, q kPa, envelope mean, envelope sd) of a run; envelope NaN for a log."""
    e, q = run_curve(path)
    if path.endswith(".log"):
        nan = np.full(len(e), np.nan)
        return e, q, nan, nan
    rows = list(csv.DictReader(open(path + "/timeseries.csv")))
    m = [0.0] + [float(r.get("envelope_q", "nan")) / 1e3 for r in rows]
    s = [np.nan] + [float(r.get("envelope_q_sd", "nan")) / 1e3 for r in rows]
    return e, q, np.array(m), np.array(s)

def main():
    runs = [a.split("=", 1) for a in sys.argv[1:]]
    if not runs or any(len(r) != 2 for r in runs):
        sys.exit(__doc__)
    curves = [(label, curve(path)) for label, path in runs]
    e0, _, m0, s0 = curves[0][1]
    print("| strain | envelope (first run) | " + " | ".join(l for l, _ in curves) + " |")
    print("|---" * (2 + len(curves)) + "|")
    for x in (0.001, 0.005, 0.009, 0.013, 0.017, 0.019, 0.021, 0.025, 0.03, 0.035, 0.04, 0.045):
        m, s = np.interp(x, e0, m0), np.interp(x, e0, s0)
        cells = []
        for _, (e, q, _, _) in curves:
            if x > e[-1] + 1e-9:
                cells.append("")
                continue
            v = np.interp(x, e, q)
            cells.append("%.1f (%+.2f sd)" % (v, (v - m) / s) if np.isfinite(s) else "%.1f" % v)
        env = "%.1f ± %.1f" % (m, s) if x <= e0[-1] + 1e-9 else ""
        print("| %.1f %% | %s | %s |" % (100 * x, env, " | ".join(cells)))
    peaks = []
    for _, (e, q, _, _) in curves:
        k = int(np.argmax(q))
        peaks.append("%.1f at %.2f %%" % (q[k], 100 * e[k]))
    print("| peak | | " + " | ".join(peaks) + " |")

if __name__ == "__main__":
    main()
