#!/usr/bin/env python3
"""The past-the-peak figure of docs/fem.md and docs/multiscale.md (numpy and matplotlib:
apt-get install python3-numpy python3-matplotlib; setup.sh does not, the build and tests need
neither).

Usage: python3 docs/scripts/path_figure.py OUT.png STUDY.json [STUDY.json ...]
       python3 docs/scripts/path_figure.py --inset X0,X1,Y0,Y1 OUT.png STUDY.json ...
(the inset's strain range in % and stress range in kPa; by default that of the softening
Drucker-Prager study around its peak)
Each STUDY.json is the stdout (or the --fields folder's study.json) of `mesogran localisation`.
Left: axial stress against axial strain, each run's first step with a point of W2 < 0 marked
(a circle) and its peak (a cross); an inset magnifies the peak, where a snap-back turns the
curve back. Right: the area fraction where the normalised W2 of the step is <= 0.
"""
import json
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def label(r):
    model = "classical" if r["model"] == "classical" else "2nd gradient D=%g N" % r["modulus_N"]
    return "%s, %d cells" % (model, r["cells_x"])


def main(out, studies, box=(0.95, 1.3, 300, 425)):
    runs = [r for s in studies for r in json.load(open(s))["runs"]]
    fig, (curves, w2) = plt.subplots(1, 2, figsize=(12, 4.8))
    inset = curves.inset_axes([0.5, 0.45, 0.45, 0.5])
    for r in runs:
        e = np.array(r["strain"]) * 100
        s = np.array(r["stress_Pa"]) / 1e3
        style = "-" if r["model"] == "classical" else "--"
        (line,) = curves.plot(e, s, style, lw=1.2, label=label(r))
        c = line.get_color()
        inset.plot(e, s, style, color=c, lw=1.2, marker=".", ms=3)
        first = r["first_w2_negative"]
        if first["step"] >= 0:
            for ax in (curves, inset):
                ax.plot(first["strain"] * 100, first["stress_Pa"] / 1e3, "o", mfc="none", color=c)
        for ax in (curves, inset):
            ax.plot(r["peak_strain"] * 100, r["peak_stress_Pa"] / 1e3, "x", color=c)
        w2.plot(e, r["w2_negative_area_fraction"], style, color=c, lw=1.2, label=label(r))
    inset.set_xlim(box[0], box[1])
    inset.set_ylim(box[2], box[3])
    inset.tick_params(labelsize=7)
    curves.set_xlabel("axial strain (%)")
    curves.set_ylabel("axial stress (kPa)")
    curves.legend(fontsize=7, loc="lower left")
    w2.set_xlabel("axial strain (%)")
    w2.set_ylabel("area fraction with W2 <= 0 in the step")
    w2.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out, dpi=80)


if __name__ == "__main__":
    args = sys.argv[1:]
    if args[0] == "--inset":
        main(args[2], args[3:], tuple(float(v) for v in args[1].split(",")))
    else:
        main(args[0], args[1:])
