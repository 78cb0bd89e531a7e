#!/usr/bin/env python3
"""Where W2 first vanishes in REV localisation studies (docs/multiscale.md, "Where W2 first
vanishes, against chance"; numpy and matplotlib, as localisation_figure.py).

Usage: python3 docs/scripts/w2_window_figure.py STUDY_DIR [STUDY_DIR ...] OUT.png
Top, one panel a study: the area fraction with W2 <= 0 over windows of the platen's travel
(macro, w2_window) and per step (the REVs' Weber meso W2, meso_w2) against the axial strain,
the share of each window's W2 <= 0 area lying in the band (dots) and the band's share of the
area (dashed: what random places give); the peak as a vertical line. Below: the shear strain
grown since the peak (grey), the band's centre line and half-width (band_across), and the
points of the first window with W2 < 0 (red) and the first meso W2 < 0 (blue cross).
"""
import json
import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from study_runs import name  # noqa: E402


def band_lines(a, width, height):
    """The band's centre line and its two edges (half its width off), as (xs, ys) pairs."""
    s = 1.0 if a["rises"] == "right" else -1.0
    t = math.radians(a["angle_deg"])
    n = np.array([-math.sin(t) * s, math.cos(t)])
    d = np.array([math.cos(t) * s, math.sin(t)])
    out = []
    for off in (0.0, -0.5 * a["width_m"], 0.5 * a["width_m"]):
        p0 = (a["offset_m"] + off) * n
        lam = np.linspace(-2 * height, 2 * height, 400)
        xy = p0[None, :] + lam[:, None] * d[None, :]
        keep = (xy[:, 0] >= 0) & (xy[:, 0] <= width) & (xy[:, 1] >= 0) & (xy[:, 1] <= height)
        out.append((xy[keep, 0], xy[keep, 1]))
    return out


def main(studies, out):
    runs = []
    for study in studies:
        j = json.load(open(study + "/study.json"))
        for r in j["runs"]:
            if "w2_window" in r:
                runs.append((study, j["setup"], r))
    if not runs:
        sys.exit("no run with w2_window in " + " ".join(studies))
    fig, ax = plt.subplots(2, len(runs), figsize=(4.2 * len(runs), 8.5), squeeze=False,
                           gridspec_kw={"height_ratios": [1, 1.6]})
    for i, (study, setup, r) in enumerate(runs):
        w = r["w2_window"]
        strain = np.array(r["strain"]) * 100
        ws = [strain[k] for k in w["step"]]
        a = ax[0][i]
        a.plot(ws, w["negative_area_fraction"], "-", color="C3", label="macro W2 ≤ 0, windows")
        meso = r.get("meso_w2", {}).get("negative_area_fraction", [])
        if meso:
            a.plot(strain[:len(meso)], meso, "-", color="C0", lw=0.8,
                   label="meso (Weber) W2 ≤ 0, steps")
        inband = w.get("negative_area_share_in_band", [])
        if inband:
            pts = [(x, v) for x, v in zip(ws, inband) if v >= 0]
            if pts:
                a.plot(*zip(*pts), ".", color="k", ms=4, label="share of it in the band")
            a.axhline(w["band_area_share"], color="k", ls="--", lw=0.8,
                      label="band's share of the area")
        a.axvline(100 * r["peak_strain"], color="grey", lw=0.8)
        a.set_xlabel("axial strain (%)")
        a.set_ylim(0, 1)
        a.set_title("%s, %d x %d" % (study.rstrip("/").split("/")[-1], r["cells_x"], r["cells_y"]),
                    fontsize=9)
        if i == 0:
            a.set_ylabel("area fraction")
            a.legend(fontsize=7, loc="upper left")
        b = ax[1][i]
        d = np.loadtxt("%s/%s.csv" % (study, name(r)), delimiter=",", skiprows=1)
        b.scatter(d[:, 0], d[:, 1], c=d[:, 3], cmap="Greys", s=4)
        width, height = setup["width_m"], setup["height_m"]
        if r.get("band_across", {}).get("width_m", -1) > 0:
            for k, (x, y) in enumerate(band_lines(r["band_across"], width, height)):
                b.plot(x, y, "-" if k == 0 else ":", color="C2", lw=1)
        f = w["first_negative"]
        if f["window"] >= 0:
            b.plot(f["x_m"], f["y_m"], "o", mfc="none", mec="C3", ms=9)
        m = r.get("meso_w2", {}).get("first_negative", {"step": -1})
        if m["step"] >= 0:
            b.plot(m["x_m"], m["y_m"], "x", color="C0", ms=9)
        b.set_aspect("equal")
        b.set_xlim(0, width), b.set_ylim(0, height)
        b.set_title("first window W2 < 0 (o) at %.2f %%, meso (x) at %s" % (
            f.get("strain", float("nan")) * 100,
            "%.2f %%" % (100 * m["strain"]) if m["step"] >= 0 else "none"), fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=110)


if __name__ == "__main__":
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    main(sys.argv[1:-1], sys.argv[-1])
