#!/usr/bin/env python3
"""The REVs' kinetic energy and bursts along a localisation study's path (`mesogran localisation`
with REVs, `kinetics` in study.json), beside two null models.

usage: kinetics_table.py STUDY_DIR...   (numpy: apt-get install python3-numpy)

A burst is a cluster of at least 5 neighbouring grains each above 5 x the REV's mean grain
kinetic energy at the end of a step (coupling/rev_meso.hpp). Null models: in time, the burst
area fraction of the hardening steps (before the switch to path control), where nothing
localises; in space, the band's share of the area, which bursts placed at random would give,
with the scatter of that share for as many points drawn at random (binomial).
"""
import json
import math
import os
import sys

import numpy as np

from study_runs import name


def spread(values):
    """mean +- sd of a list ('-' when empty)."""
    v = np.asarray([x for x in values if x >= 0], dtype=float)
    return "%.2f +- %.2f (%d)" % (v.mean(), v.std(ddof=1) if v.size > 1 else 0, v.size) if v.size else "-"


def band_distance(band, x, y):
    """Distance (m) of points from the band's centre line (fem/band_profile.hpp)."""
    t = math.radians(band["angle_deg"])
    s = 1.0 if band["rises"] == "right" else -1.0
    return np.abs(-math.sin(t) * s * x + math.cos(t) * y - band["offset_m"])


def fixed_reference_lines(study, r, peak, hard, after):
    """Events against one fixed reference, as the thesis's (4.2.1): an REV whose kinetic energy
    exceeds 5 x the area-mean REV kinetic energy over the steps past the peak (the flowing
    branch), from <run>_kinetics.csv."""
    path = "%s/%s_kinetics.csv" % (study, name(r))
    if not os.path.exists(path):
        return ["  (no %s: per-point kinetics not written by this build)" % os.path.basename(path)]
    d = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    steps = (d.shape[1] - 3) // 2
    x, y, w = d[:, 0], d[:, 1], d[:, 2]
    ek = d[:, 3:3 + steps].T  # steps x points, step t + 1 of the path in row t
    post = [t - 1 for t in after if t - 1 < steps]
    ref = float((ek[post] * w).sum() / (w.sum() * len(post)))
    event = ek > 5 * ref
    frac = (event * w).sum(axis=1) / w.sum()
    out = ["  fixed reference: 5 x the area-mean REV kinetic energy past the peak (that mean %.3e J):"
           % ref,
           "    REVs above it: hardening steps %s, up to the peak %s, after it %s"
           % (spread(frac[[t - 1 for t in hard]]), spread(frac[:peak]), spread(frac[post]))]
    band = r.get("band_across", {})
    if band.get("width_m", -1) > 0:
        inside = band_distance(band, x, y) <= 0.5 * band["width_m"]
        share = [((event[t] & inside) * w).sum() / (event[t] * w).sum() if event[t].any() else -1
                 for t in range(steps)]
        share = np.asarray(share)
        out.append("    share of their area in the band: up to the peak %s, after it %s (the "
                   "band's area share %.2f)" % (spread(share[:peak]), spread(share[post]),
                                               (inside * w).sum() / w.sum()))
        own = [(ek[t][inside] * w[inside]).sum() / w[inside].sum() for t in range(steps)]
        out.append("    REV kinetic energy in the band over its fixed reference: at the peak "
                   "%.2f, largest %.2f" % (own[peak - 1] / ref, max(own) / ref))
    return out


def run_lines(study, r):
    k = r.get("kinetics")
    if not k or not k["kinetic_mean_J"]:
        return ["%s: no kinetics (a study from before them, or a law without grains)" % study]
    strain = np.asarray(r["strain"])
    burst = np.asarray(k["burst_area_fraction"])
    ek = np.asarray(k["kinetic_mean_J"])
    peak = int(np.argmax(r["stress_Pa"]))
    switch = r["first_controlled_step"] if r["first_controlled_step"] > 0 else len(strain)
    points = 4 * r["cells_x"] * r["cells_y"]
    hard = range(1, switch)  # displacement steps before path control
    after = range(peak + 1, len(strain))
    out = ["%s, %d x %d, D = %g N: peak at %.2f %% (step %d), path control from step %d"
           % (study, r["cells_x"], r["cells_y"], r["modulus_N"], 100 * strain[peak], peak, switch)]
    out.append("  burst area fraction: hardening steps %s, after the peak %s"
               % (spread(burst[list(hard)]), spread(burst[list(after)])))
    out.append("  REV kinetic energy (area mean): step 1 %.3e J, at the peak %.3e J (%.1f x), "
               "largest %.3e J at %.2f %%, last %.3e J"
               % (ek[1], ek[peak], ek[peak] / ek[1], ek.max(), 100 * strain[int(np.argmax(ek))],
                  ek[-1]))
    out += fixed_reference_lines(study, r, peak, hard, after)
    band = k["band_area_share"]
    inside = np.asarray(k["burst_area_share_in_band"])
    ratio = np.asarray(k["kinetic_in_band_over_outside"])
    if band < 0 or inside.size == 0:
        out.append("  no band across the sample: nothing to place the bursts against")
        return out
    # random placement of n burst points with the band's area share: sd sqrt(b (1 - b) / n)
    n = np.maximum(burst * points, 1)
    sd = np.sqrt(band * (1 - band) / n)
    out.append("  share of the burst area in the band (band's share %.2f; random placement's sd "
               "%.2f-%.2f): up to the peak %s, after it %s"
               % (band, sd[1:].min(), sd[1:].max(), spread(inside[1:peak + 1]),
                  spread(inside[list(after)])))
    out.append("  kinetic energy in the band over outside: up to the peak %s, after it %s"
               % (spread(ratio[1:peak + 1]), spread(ratio[list(after)])))
    for lo in np.arange(0, strain.max(), 0.005):
        sel = [i for i in range(1, len(strain)) if lo <= strain[i] < lo + 0.005]
        if sel:
            out.append("    %.1f-%.1f %%: %2d steps, bursts on %s of the area, %s of them in the "
                       "band, kinetic in / out %s"
                       % (100 * lo, 100 * (lo + 0.005), len(sel), spread(burst[sel]),
                          spread(inside[sel]), spread(ratio[sel])))
    return out


def main(studies):
    for study in studies:
        with open(study + "/study.json") as f:
            for r in json.load(f)["runs"]:
                print("\n".join(run_lines(study, r)))


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])
