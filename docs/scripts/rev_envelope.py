#!/usr/bin/python3
"""The REV scatter of a biaxial response: q = sigma_xx - sigma_yy (kPa) against the axial strain
of runs that each use one library sample alone (a homogeneous 2 x 1 element test), as mean,
sd, min and max over the samples at every 0.1 % of strain (linear interpolation on the load, so
cut steps are read right), and each sample's peak. Optional --compare RUN: the q of a run
(a multiscale folder, or a Guo & Zhao log with GZSTEP lines) beside the envelope, in sd.
Usage: rev_envelope.py [--csv OUT] [--compare RUN ...] DIR1 DIR2 ...
(docs/multiscale.md, "Past the peak", has the commands of the runs.)"""
import argparse, csv, re
import numpy as np

def run_curve(path):
    """(axial strain, q in kPa) of a multiscale folder or a Guo & Zhao log."""
    if path.endswith(".log"):
        e, q = [0.0], [0.0]
        for line in open(path):
            if line.startswith("GZSTEP"):
                f = line.split()
                e.append(1e-3 * int(f[1]))
                q.append(-(float(f[4]) / float(f[5])) / 1e3 - 100.0)  # sigma_xx = -100 kPa
        return np.array(e), np.array(q)
    rows = list(csv.DictReader(open(path + "/timeseries.csv")))
    e = [0.0] + [float(r["load"]) for r in rows]
    q = [0.0] + [(float(r["sigma_xx"]) - float(r["sigma_yy"])) / 1e3 for r in rows]
    return np.array(e), np.array(q)

def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--csv")
    ap.add_argument("--compare", action="append", default=[])
    ap.add_argument("dirs", nargs="+")
    a = ap.parse_args()
    curves = [run_curve(d) for d in a.dirs]
    end = min(c[0][-1] for c in curves)
    grid = np.round(np.arange(1e-3, end + 1e-9, 1e-3), 6)
    Q = np.array([np.interp(grid, e, q) for e, q in curves])
    mean, sd = Q.mean(0), Q.std(0, ddof=1)
    cmp = [(c, run_curve(c)) for c in a.compare]
    print("strain_%  mean_kPa  sd_kPa  min_kPa  max_kPa" + "".join("  %s(sd)" % c for c, _ in cmp))
    rows = []
    for i, g in enumerate(grid):
        extra = ""
        for _, (e, q) in cmp:
            extra += "  %.1f(%+.1f)" % (np.interp(g, e, q), (np.interp(g, e, q) - mean[i]) / sd[i]) \
                if g <= e[-1] + 1e-9 else "  -"
        print("%.1f  %.1f  %.1f  %.1f  %.1f%s" % (100 * g, mean[i], sd[i], Q[:, i].min(), Q[:, i].max(), extra))
        rows.append([g, mean[i], sd[i], Q[:, i].min(), Q[:, i].max()])
    peaks = np.array([[q.max(), e[q.argmax()]] for e, q in curves])
    for d, (p, at) in zip(a.dirs, peaks):
        print("peak %s: %.1f kPa at %.2f %%" % (d, p, 100 * at))
    print("peak over samples: %.1f +- %.1f kPa at %.2f +- %.2f %%" % (
        peaks[:, 0].mean(), peaks[:, 0].std(ddof=1), 100 * peaks[:, 1].mean(), 100 * peaks[:, 1].std(ddof=1)))
    for c, (e, q) in cmp:
        print("peak %s: %.1f kPa at %.2f %% (last strain %.2f %%)" % (c, q.max(), 100 * e[q.argmax()], 100 * e[-1]))
    if a.csv:
        with open(a.csv, "w") as f:
            w = csv.writer(f)
            w.writerow(["axial_strain", "q_mean_kPa", "q_sd_kPa", "q_min_kPa", "q_max_kPa"])
            w.writerows(rows)


if __name__ == "__main__":
    main()
