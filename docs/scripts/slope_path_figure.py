#!/usr/bin/env python3
"""The slope-past-its-peak figure of docs/multiscale.md and docs/fem.md (numpy and matplotlib:
apt-get install python3-numpy python3-matplotlib; the build and tests need neither).

Usage: python3 docs/scripts/slope_path_figure.py OUT.png --study STUDY.json [--study ...]
           [--run LABEL=DIR ...]
STUDY.json: the stdout (or --fields study.json) of `mesogran localisation --geometry slope`;
DIR: a `mesogran multiscale` slope run folder (its timeseries.csv).
Left: the continuum softening slope, gravity factor against the crest's displacement
magnitude, each run's first limit point marked. Right: the multiscale slopes, the same axes,
with the points of each step where macro W2 <= 0 covers some area filled.
"""
import csv
import json
import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main(argv):
    out, studies, runs = argv[0], [], []
    i = 1
    while i < len(argv):
        if argv[i] == "--study":
            studies.append(argv[i + 1])
        elif argv[i] == "--run":
            runs.append(argv[i + 1].split("=", 1))
        else:
            sys.exit("unknown argument " + argv[i])
        i += 2
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.2))
    for path in studies:
        for r in json.load(open(path))["runs"]:
            model = "classical" if r["model"] == "classical" else "2nd gradient D=%g N" % r["modulus_N"]
            u = [1e3 * x for x in r["crest_displacement_m"]]
            line, = a.plot(u, r["gravity_factor"], lw=1.2,
                           ls="-" if r["model"] == "classical" else "--",
                           label="%s, %d cells/height" % (model, r["cells_per_height"]))
            if r["peak_gravity_factor"] > 0:
                a.plot(1e3 * r["crest_displacement_at_peak_m"], r["peak_gravity_factor"], "x",
                       color=line.get_color())
    a.set_xlabel("crest displacement [mm]")
    a.set_ylabel("gravity factor [-]")
    a.set_title("continuum softening slope, arc length")
    a.legend(fontsize=7)
    for name, d in runs:
        rows = list(csv.DictReader(open(d + "/timeseries.csv")))
        u = [1e3 * math.hypot(float(x["ux_control"]), float(x["uy_control"])) for x in rows]
        g = [float(x["load"]) for x in rows]
        neg = [float(x["W2_macro_negative_fraction"]) > 0 for x in rows]
        line, = b.plot(u, g, "-o", ms=3, lw=1, label=name)
        b.plot([x for x, n in zip(u, neg) if n], [y for y, n in zip(g, neg) if n], "o", ms=6,
               mfc="none", color=line.get_color())
    b.set_xlabel("crest displacement [mm]")
    b.set_ylabel("gravity factor [-]")
    b.set_title("multiscale slope, arc length (rings: W2 <= 0)")
    b.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out, dpi=110)


if __name__ == "__main__":
    main(sys.argv[1:])
