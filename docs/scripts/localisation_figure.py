#!/usr/bin/env python3
"""The figure of the localisation study in docs/fem.md (numpy and matplotlib: apt-get install
python3-numpy python3-matplotlib; setup.sh does not, the build and tests need neither).

Usage: python3 docs/scripts/localisation_figure.py STUDY_DIR [STUDY_DIR ...] OUT.png
STUDY_DIR is the --fields folder of `mesogran localisation` (study.json and one CSV per run);
the runs of several studies are drawn side by side.
Top: axial stress against axial strain for every run. Below: the plastic shear strain grown
since the peak at every Gauss point, one panel per run (classical left, second gradient right),
titled with the band's width by rows and, for REV runs (whose corner hot spot throws the rows),
read across the band (the study's band_across, or band_table.py's same measure for older runs).
"""
import json
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from study_runs import name  # noqa: E402
import band_table  # noqa: E402


def across(r, d, width, height):
    """The band's width read across it (m; nan: none)."""
    if "band_across" in r:
        w = r["band_across"]["width_m"]
        return w if w > 0 else float("nan")
    line = band_table.best_line(d[:, 0], d[:, 1], d[:, 3], width, height)
    return band_table.half_width(*band_table.profile(d[:, 0], d[:, 1], d[:, 3], width, line))


def main(studies, out):
    runs = []
    for study in studies:
        j = json.load(open(study + "/study.json"))
        for r in j["runs"]:
            r["dir"], r["setup"] = study, j["setup"]
            runs.append(r)
    fig = plt.figure(figsize=(3 * len(runs) / 1.3, 9))
    grid = fig.add_gridspec(2, len(runs), height_ratios=[1, 1.6])
    curves = fig.add_subplot(grid[0, :])
    for r in runs:
        label = "%s, %d x %d cells" % (r["model"], r["cells_x"], r["cells_y"])
        if r["setup"].get("law") == "REV library":
            label += ", REV/Seed=%d" % band_table.seed(r)
        style = "--" if r["model"] == "classical" else "-"
        curves.plot(np.array(r["strain"]) * 100, np.array(r["stress_Pa"]) / 1e3, style, label=label)
    curves.set_xlabel("axial strain (%)")
    curves.set_ylabel("axial stress (kPa)")
    curves.legend(fontsize=7)
    for k, r in enumerate(runs):
        ax = fig.add_subplot(grid[1, k])
        d = np.loadtxt("%s/%s.csv" % (r["dir"], name(r)), delimiter=",", skiprows=1)
        ax.scatter(d[:, 0], d[:, 1], c=d[:, 3], s=2 if r["cells_x"] > 20 else 5, cmap="viridis")
        ax.set_aspect("equal")
        title = "%s\n%d cells, band %.3g m" % (r["model"], r["cells_x"], r["band_width_m"])
        if r["setup"].get("law") == "REV library":
            w = across(r, d, r["setup"]["width_m"], r["setup"]["height_m"])
            title = "REV/Seed=%d\n%d cells, band across it %s" % (
                band_table.seed(r), r["cells_x"], "none" if np.isnan(w) else "%.3g m" % w)
        ax.set_title(title, fontsize=7)
        ax.locator_params(nbins=3)
    fig.tight_layout()
    fig.savefig(out, dpi=70)


if __name__ == "__main__":
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    main(sys.argv[1:-1], sys.argv[-1])
