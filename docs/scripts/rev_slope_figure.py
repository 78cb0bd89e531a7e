#!/usr/bin/env python3
"""The REV slope figure of docs/multiscale.md (numpy and matplotlib: apt-get install
python3-numpy python3-matplotlib; the build and tests need neither).

Usage: python3 docs/scripts/rev_slope_figure.py OUT.png DIR [DIR ...]
DIR: a --fields folder of `mesogran localisation --geometry slope --rev-scene ...` (its
study.json). Left: gravity factor against the crest's displacement, one curve per run, the
first limit point marked. Right: the area fraction where W2 <= 0 over each step (macro solid,
the REVs' meso Weber W2 dashed) step by step (the peak's step marked: past it the crest moves
back, then on), with each run's noise floor
(dotted): the largest fraction over its ramp and load-controlled steps, before the arc-length
path, which load the slope monotonically only in the mean.
"""
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def label(run):
    model = ("classical" if run["model"] == "classical"
             else "SG, D = %g N" % run["modulus_N"])
    return "%s, %d cells/height" % (model, run["cells_per_height"])


def main(out, dirs):
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4.2))
    for d in dirs:
        for r in json.load(open(os.path.join(d, "study.json")))["runs"]:
            crest = 1e3 * np.array(r["crest_displacement_m"])
            load = np.array(r["gravity_factor"])
            line, = left.plot(crest, load, "-", lw=1.2, label=label(r))
            if r["peak_gravity_factor"] > 0:
                left.plot(1e3 * r["crest_displacement_at_peak_m"], r["peak_gravity_factor"], "o",
                          color=line.get_color())
            first = r["first_arc_length_step"]
            if r["peak_gravity_factor"] > 0:
                right.axvline(int(np.argmax(load == r["peak_gravity_factor"])), ls="-.",
                              color=line.get_color(), lw=0.6)
            for key, style in (("w2_negative_area_fraction", "-"),
                               ("meso_w2_negative_area_fraction", "--")):
                f = np.array(r[key])
                if f.size == 0:
                    continue
                right.plot(np.arange(f.size), f, style, color=line.get_color(), lw=1.0)
                if key.startswith("w2") and first > 0:
                    right.axhline(f[:first].max(), ls=":", color=line.get_color(), lw=0.8)
    left.set_xlabel("crest displacement [mm]")
    left.set_ylabel("gravity factor [g]")
    left.legend(fontsize=7)
    right.set_xlabel("step (peak: dash-dot)")
    right.set_ylabel("area fraction with W2 <= 0 over the step")
    right.set_title("macro (solid), meso Weber (dashed), noise floor (dotted)", fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=110)


if __name__ == "__main__":
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2:])
