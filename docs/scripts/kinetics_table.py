#!/usr/bin/env python3
"""The REVs' kinetic energy and bursts along a localisation study's path (`mesogran localisation`
with REVs: `kinetics` in study.json and <run>_kinetics.csv), beside null models.

usage: kinetics_table.py STUDY_DIR...   (numpy: apt-get install python3-numpy)

Two detectors.
- The REV's own burst clusters (coupling/rev_meso.hpp): at least 5 neighbouring grains each
  above 5 x the REV's mean grain kinetic energy at the end of the step. Its reference is the
  REV's own instantaneous mean, so it sees the shape of the REV's kinetic-energy field, not its
  level.
- Kinetic events against one fixed reference, as the thesis's criterion (4.2.1: five times the
  mean at critical state): an REV whose kinetic energy exceeds 5 x the area-mean REV kinetic
  energy over the steps past the peak (the flowing branch). From the CSV.
Null models: in time, the hardening steps (before path control, nothing localises there); in
space, the band's share of the area (random places), with the binomial scatter of that share
for as many points placed at random. The kinetic energy in the band over that outside is read
against its own scatter up to the peak (mean + 3 sd).
"""
import json
import os
import sys

import numpy as np

from study_runs import band_distance, name


def spread(values, digits=2):
    """mean +- sd (count) of the entries >= 0 of a list ('-' when none)."""
    v = np.asarray([x for x in values if x >= 0], dtype=float)
    if not v.size:
        return "-"
    f = "%%.%df" % digits
    return (f + " +- " + f + " (%d)") % (v.mean(), v.std(ddof=1) if v.size > 1 else 0, v.size)


def load_points(study, r):
    """x, y, weight and the kinetic energy (steps x points; row t is step t + 1), or None."""
    path = "%s/%s_kinetics.csv" % (study, name(r))
    if not os.path.exists(path):
        return None
    d = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    steps = (d.shape[1] - 3) // 2
    return d[:, 0], d[:, 1], d[:, 2], d[:, 3:3 + steps].T


def fixed_reference_events(r, pts):
    """The thesis's fixed-reference events (4.2.1) from a run's points (load_points): the
    reference (the area-mean REV kinetic energy over the steps past the peak, J), the events
    (steps x points, row 0 the initial state's: none), each step's area fraction of REVs above
    5 x the reference and the share of that area in the band (-1: no event; None: no band)."""
    x, y, w, e = pts
    peak = int(np.argmax(r["stress_Pa"]))
    ref = float((e[peak:] * w).sum() / (w.sum() * (len(e) - peak)))
    events = np.vstack([np.zeros(len(w), bool), e > 5 * ref])
    frac = (events * w).sum(axis=1) / w.sum()
    band = r.get("band_across", {})
    share = None
    if band.get("width_m", -1) > 0:
        inside = band_distance(band, x, y) <= 0.5 * band["width_m"]
        share = np.array([((ev & inside) * w).sum() / (ev * w).sum() if ev.any() else -1
                          for ev in events])
    return ref, events, frac, share


def first_step(mask, strain):
    """'step s (strain %)' of the first True, or 'none'."""
    t = int(np.argmax(mask)) if np.any(mask) else -1
    return "step %d (%.2f %%)" % (t, 100 * strain[t]) if t >= 0 else "none"


def run_lines(study, r):
    k = r.get("kinetics")
    if not k or not k["kinetic_mean_J"]:
        return ["%s: no kinetics (a study from before them, or a law without grains)" % study]
    strain = np.asarray(r["strain"])
    burst = np.asarray(k["burst_area_fraction"])
    ek = np.asarray(k["kinetic_mean_J"])
    n = len(strain)
    peak = int(np.argmax(r["stress_Pa"]))
    switch = r["first_controlled_step"] if r["first_controlled_step"] > 0 else n
    hard, up, after = list(range(1, switch)), list(range(1, peak + 1)), list(range(peak + 1, n))
    pts = load_points(study, r)
    out = ["%s, %d x %d, D = %g N: peak at %.2f %% (step %d), path control from step %d"
           % (study, r["cells_x"], r["cells_y"], r["modulus_N"], 100 * strain[peak], peak, switch)]
    out.append("  REV kinetic energy (area mean): step 1 %.3e J, at the peak %.3e J (%.1f x), "
               "largest %.3e J at %.2f %%" % (ek[1], ek[peak], ek[peak] / ek[1], ek.max(),
                                             100 * strain[int(np.argmax(ek))]))
    out.append("  REVs with their own burst cluster (area): hardening steps %s, after the peak %s"
               % (spread(burst[hard]), spread(burst[after])))
    band = r.get("band_across", {})
    has_band = band.get("width_m", -1) > 0 and len(k["burst_area_share_in_band"]) == n
    if has_band:
        share = k["band_area_share"]
        inside_share = np.asarray(k["burst_area_share_in_band"])
        points = len(pts[0]) if pts else 9 * r["cells_x"] * r["cells_y"]
        sd = np.sqrt(share * (1 - share) / np.maximum(burst[1:] * points, 1))
        out.append("    their area's share in the band (band %.2f, random placement's sd %.2f-%.2f):"
                   " up to the peak %s, after it %s" % (share, sd.min(), sd.max(),
                                                       spread(inside_share[up]),
                                                       spread(inside_share[after])))
        ratio = np.asarray(k["kinetic_in_band_over_outside"])
        floor = ratio[up].mean() + 3 * ratio[up].std(ddof=1)
        above = ratio > floor
        stays = [t for t in range(1, n) if above[t:].all()]
        out.append("  kinetic energy in the band over outside: up to the peak %s, after it %s; "
                   "first above %.3f (mean + 3 sd up to the peak) at %s, above it from %s on"
                   % (spread(ratio[up]), spread(ratio[after]), floor, first_step(above, strain),
                      first_step(np.arange(n) == (stays[0] if stays else -1), strain)))
    events = None
    if pts:
        ref, events, frac, ev_in = fixed_reference_events(r, pts)
        out.append("  REVs above 5 x the mean past the peak (%.3e J), area: hardening steps %s, "
                   "up to the peak %s, after it %s; first at %s"
                   % (ref, spread(frac[hard], 3), spread(frac[up], 3), spread(frac[after], 3),
                      first_step(events.any(axis=1), strain)))
        if has_band:
            t0 = int(np.argmax(events.any(axis=1)))
            out.append("    their area's share in the band: the first step's %.2f, up to the "
                       "peak %s, after it %s" % (ev_in[t0], spread(ev_in[up]),
                                                 spread(ev_in[after])))
    for lo in np.arange(0, strain.max(), 0.005):
        sel = [t for t in range(1, n) if lo <= strain[t] < lo + 0.005]
        if not sel:
            continue
        line = "    %.1f-%.1f %%: %2d steps, own bursts %s" % (100 * lo, 100 * (lo + 0.005),
                                                              len(sel), spread(burst[sel]))
        if has_band:
            line += ", in band %s, kinetic in / out %s" % (spread(inside_share[sel]),
                                                            spread(ratio[sel]))
        if events is not None:
            line += ", fixed-reference events %s" % spread(frac[sel], 3)
            if has_band:
                line += ", in band %s" % spread(ev_in[sel])
        out.append(line)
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
