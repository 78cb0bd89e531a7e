#!/usr/bin/env python3
"""The REV slope's band on each mesh, in metres (docs/multiscale.md; numpy and matplotlib:
apt-get install python3-numpy python3-matplotlib; the build and tests need neither).

Usage: python3 docs/scripts/rev_slope_band.py [--fall] OUT.png DIR [DIR ...]
DIR: a --fields folder of `mesogran localisation --geometry slope --rev-scene ...` (study.json
and one CSV per run). One panel per run, on the same axes in metres: the shear strain grown
since the peak at the end of the run (--fall: where the load first fell 10 % below the peak,
band_at_fall and <run>_fall.csv), as cell means (the 9 Gauss points of a Q2 cell), the
cells above half the largest growth (the band measure's, which leaves out a quarter of the
height around the toe) outlined in red.
"""
import csv
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def main(argv):
    fall = argv[0] == "--fall"
    argv = argv[1:] if fall else argv
    out, dirs = argv[0], argv[1:]
    runs = []
    for d in dirs:
        for run in json.load(open(os.path.join(d, "study.json")))["runs"]:
            name = ("classical_%d.csv" % run["cells_per_height"] if run["model"] == "classical"
                    else "second_gradient_D%g_%d.csv" % (run["modulus_N"],
                                                         run["cells_per_height"]))
            if fall:
                if run.get("band_at_fall", {"step": -1})["step"] < 0:
                    continue  # the load did not fall so far, or a run before the record
                name = name.replace(".csv", "_fall.csv")
                state = run["band_at_fall"]
                run["state"] = "%.1f g at %.1f mm, 10 %% below the peak" % (
                    state["gravity_factor"], 1e3 * state["crest_displacement_m"])
                run["band_width_m"], run["band_width_cells"] = (state["band_width_m"],
                                                                state["band_width_cells"])
            else:
                run["state"] = "end: " + (run["stopped"] or "twice the peak displacement")
            run["csv"] = os.path.join(d, name)
            runs.append(run)
    fig, ax = plt.subplots(1, len(runs), figsize=(4.6 * len(runs), 3.6), squeeze=False)
    for a, r in zip(ax[0], runs):
        p = np.array([[float(row["x_m"]), float(row["y_m"]), float(row["growth_since_peak"])]
                      for row in csv.DictReader(open(r["csv"]))])
        cells = p.reshape(-1, 9, 3).mean(axis=1)
        n = r["cells_per_height"]
        size = 14.0 * (16.0 / n) ** 2  # squares about a cell wide
        s = a.scatter(cells[:, 0], cells[:, 1], c=cells[:, 2], s=size, marker="s",
                      cmap="viridis")
        toe = np.array([cells[:, 0].max(), 0.0])
        far = np.hypot(cells[:, 0] - toe[0], cells[:, 1] - toe[1]) > 0.25
        band = far & (cells[:, 2] > 0.5 * cells[far, 2].max())
        a.scatter(cells[band, 0], cells[band, 1], s=size, marker="s", facecolors="none",
                  edgecolors="red", linewidths=0.6)
        a.set_aspect("equal")
        a.set_title("%d cells/height: band %.3f m = %.2f cells\n(%s)" % (
            n, r["band_width_m"], r["band_width_cells"], r["state"]), fontsize=8)
        a.set_xlabel("x [m]")
        plt.colorbar(s, ax=a, shrink=0.7, label="shear strain since the peak")
    ax[0][0].set_ylabel("y [m]")
    plt.tight_layout()
    plt.savefig(out, dpi=90)


if __name__ == "__main__":
    if len(sys.argv) < 3 or (sys.argv[1] == "--fall" and len(sys.argv) < 4):
        sys.exit(__doc__)
    main(sys.argv[1:])
