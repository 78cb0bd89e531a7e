#!/usr/bin/env python3
"""The REVs' kinetic energy and bursts along REV localisation studies (docs/multiscale.md, "The
REVs' bursts along the branch"; numpy and matplotlib, as localisation_figure.py).

Usage: python3 docs/scripts/kinetics_figure.py STUDY_DIR [STUDY_DIR ...] OUT.png
Top, one panel a study: the area fraction of REVs with their own burst cluster per step against
the axial strain, with the hardening steps' mean +- sd (the null model in time, shaded) and the
share of that area in the band (open dots); the area fraction of REVs above 5 x the mean REV
kinetic energy past the peak (x 10; kinetics_table.py) and the share of it in the band (dots);
the band's share of the area (dashed: random places); the axial stress over its peak in grey.
Below: the area-mean REV kinetic energy (log scale) and the mean kinetic energy in the band
over outside (right axis, 1 dotted).
"""
import json
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from kinetics_table import fixed_reference_events, load_points  # noqa: E402


def main(studies, out):
    runs = []
    for study in studies:
        for r in json.load(open(study + "/study.json"))["runs"]:
            if r.get("kinetics", {}).get("kinetic_mean_J"):
                runs.append((study, r))
    if not runs:
        sys.exit("no run with kinetics in " + " ".join(studies))
    fig, ax = plt.subplots(2, len(runs), figsize=(4.6 * len(runs), 8), squeeze=False,
                           gridspec_kw={"height_ratios": [1.2, 1], "hspace": 0.55, "wspace": 0.35})
    for i, (study, r) in enumerate(runs):
        k = r["kinetics"]
        strain = np.array(r["strain"]) * 100
        burst = np.array(k["burst_area_fraction"])
        switch = r["first_controlled_step"] if r["first_controlled_step"] > 0 else len(strain)
        hard = burst[1:switch]
        a = ax[0][i]
        a.plot(strain[1:], burst[1:], "-", color="C1", label="REVs with a burst (area)")
        a.axhspan(hard.mean() - hard.std(ddof=1), hard.mean() + hard.std(ddof=1), color="C1",
                  alpha=0.15, label="hardening steps, mean ± sd")
        inside = k.get("burst_area_share_in_band", [])
        if inside:
            pts = [(x, v) for x, v in zip(strain, inside) if v >= 0]
            if pts:
                a.plot(*zip(*pts), "o", mfc="none", color="C1", ms=3, label="share of it in the band")
            a.axhline(k["band_area_share"], color="k", ls="--", lw=0.8,
                      label="band's share of the area")
        p = load_points(study, r)
        if p:
            _, _, frac, share = fixed_reference_events(r, p)
            a.plot(strain[1:], 10 * frac[1:], "-", color="C3",
                   label="REVs above 5 x the mean past the peak (area x 10)")
            if share is not None:
                sh = [(x, v) for x, v in zip(strain, share) if v >= 0]
                a.plot(*zip(*sh), ".", color="C3", ms=4, label="share of them in the band")
        stress = np.array(r["stress_Pa"])
        a.plot(strain, stress / stress.max(), "-", color="grey", lw=0.8, label="stress / peak")
        a.axvline(100 * r["peak_strain"], color="grey", lw=0.8)
        a.set_ylim(0, 1.05)
        a.set_xlabel("axial strain (%)")
        a.set_title("%s, %d x %d" % (study.rstrip("/").split("/")[-1], r["cells_x"], r["cells_y"]),
                    fontsize=9)
        if i == 0:
            a.set_ylabel("area fraction")
            a.legend(fontsize=6.5, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=2)
        b = ax[1][i]
        b.semilogy(strain[1:], np.array(k["kinetic_mean_J"])[1:], "-", color="C0")
        b.axvline(100 * r["peak_strain"], color="grey", lw=0.8)
        b.set_xlabel("axial strain (%)")
        if i == 0:
            b.set_ylabel("REV kinetic energy, area mean (J)", color="C0")
        ratio = k.get("kinetic_in_band_over_outside", [])
        if ratio:
            c = b.twinx()
            pts = [(x, v) for x, v in zip(strain, ratio) if v > 0]
            if pts:
                c.plot(*zip(*pts), ".", color="C3", ms=4)
            c.axhline(1, color="C3", ls=":", lw=0.8)
            if i == len(runs) - 1:
                c.set_ylabel("kinetic energy in the band / outside", color="C3")
    fig.subplots_adjust(left=0.17, right=0.84, top=0.95, bottom=0.07)
    fig.savefig(out, dpi=110)


if __name__ == "__main__":
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    main(sys.argv[1:-1], sys.argv[-1])
