#!/usr/bin/env python3
"""The regularised-slope figure of docs/fem.md (numpy and matplotlib: apt-get install
python3-numpy python3-matplotlib; the build and tests need neither).

Usage: python3 docs/scripts/slope_band_figure.py OUT.png DIR [DIR ...]
DIR: a --fields folder of `mesogran localisation --geometry slope` (study.json and one CSV
per run). Top: gravity factor against the crest's displacement, one panel per model (classical,
each second-gradient modulus), one curve per mesh, the first limit point marked. Below: the
plastic shear strain grown since the peak, as cell means (the 9 Gauss points of a cell, as the
band measure reads it), on each model's finest mesh.
"""
import csv
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def label(run):
    if run["model"] == "classical":
        return "classical"
    return "second gradient, D = %g N (l = %.1f mm)" % (run["modulus_N"],
                                                     1e3 * run["internal_length_m"])


def csv_name(run):
    if run["model"] == "classical":
        return "classical_%d.csv" % run["cells_per_height"]
    return "second_gradient_D%g_%d.csv" % (run["modulus_N"], run["cells_per_height"])


def main(argv):
    out, dirs = argv[0], argv[1:]
    models = {}
    for d in dirs:
        for run in json.load(open(os.path.join(d, "study.json")))["runs"]:
            run["dir"] = d
            models.setdefault(label(run), []).append(run)
    names = list(models)
    fig, ax = plt.subplots(2, len(names), figsize=(5 * len(names), 8.5), squeeze=False)
    for k, name in enumerate(names):
        runs = sorted(models[name], key=lambda r: r["cells_per_height"])
        a = ax[0][k]
        for r in runs:
            crest = 1e3 * np.array(r["crest_displacement_m"])
            line, = a.plot(crest, r["gravity_factor"], ".-", ms=3,
                           label="%d cells per height, band %.3f m" %
                           (r["cells_per_height"], r["band_width_m"]))
            if r["peak_gravity_factor"] > 0:
                a.plot(1e3 * r["crest_displacement_at_peak_m"], r["peak_gravity_factor"], "x",
                       color=line.get_color(), ms=9)
        a.set_title(name, fontsize=10)
        a.set_xlabel("crest displacement (mm)")
        a.set_ylabel("gravity factor (g)")
        a.legend(fontsize=7)
        finest = runs[-1]
        p = np.array([[float(row["x_m"]), float(row["y_m"]), float(row["growth_since_peak"])]
                      for row in csv.DictReader(open(os.path.join(finest["dir"],
                                                                  csv_name(finest))))])
        cells = p.reshape(-1, 9, 3).mean(axis=1)
        b = ax[1][k]
        size = 9.0 * (32.0 / finest["cells_per_height"]) ** 2  # squares about a cell wide
        s = b.scatter(cells[:, 0], cells[:, 1], c=cells[:, 2], s=size, marker="s", cmap="viridis")
        b.set_aspect("equal")
        b.set_title("%d cells per height: growth since the peak (cell means)" %
                    finest["cells_per_height"], fontsize=9)
        plt.colorbar(s, ax=b, shrink=0.6)
    plt.tight_layout()
    plt.savefig(out, dpi=90)


if __name__ == "__main__":
    main(sys.argv[1:])
