#!/usr/bin/env python3
"""Numbers of a tilt run folder for docs/reproduction.md (standard library only).

    python3 docs/scripts/tilt_stats.py RUN_DIR

Prints the transition (summary.json), phi80 at the start and at 20/30/40 deg, the layer q/p
(Fig. 5.7: the largest q/p of each layer below the transition, and its angle), the loop
fractions per grain at 0 and 20 deg and at the transition (meso.csv, Fig. 5.19), and the loop
lifespans (meso_lifespans.json, Fig. 5.9).
"""
import csv
import json
import math
import os
import sys


def rows(path):
    with open(path, newline="") as f:
        return [r for r in csv.DictReader(f)]


def at_angle(rs, key, angle):
    """The first row at or past angle (rows in increasing angle)."""
    for r in rs:
        if float(r[key]) >= angle:
            return r
    return rs[-1]


def main(run):
    s = json.load(open(os.path.join(run, "summary.json")))
    def deg(v):  # null in summary.json: no transition
        return "none" if v is None else f"{v:.2f} deg"
    print(f"transition (1-deg window) {deg(s['transition_angle_deg'])}, first crossing "
          f"{deg(s['first_crossing_deg'])}, quasi-static I to 20 deg "
          f"{s['quasi_static_inertial_to_20deg']:.2e}, steps {s['steps']}, wall "
          f"{s['wall_seconds']:.0f} s")
    ts = [r for r in rows(os.path.join(run, "timeseries.csv")) if r["phase"] == "3"]
    # the layers and loops up to the transition (the final angle if there is none)
    t = s["first_crossing_deg"] or s["transition_angle_deg"] or s["final_angle_deg"]
    phis = [f"{a}: {float(at_angle(ts, 'slope_angle_deg', a)['porosity_phi80']):.4f}"
            for a in (0, 20, 30, 40)]
    print(f"phi80 start {s['porosity_phi80_start']:.4f}, end {s['porosity_phi80_end']:.4f}; at "
          + ", ".join(phis))
    below = [r for r in ts if float(r["slope_angle_deg"]) <= t]
    for layer in range(1, 6):
        best = max(below, key=lambda r: float(r[f"q_layer{layer}"]) /
                   max(float(r[f"p_layer{layer}"]), 1e-300))
        qp = float(best[f"q_layer{layer}"]) / float(best[f"p_layer{layer}"])
        last = ts[-1]
        qe = float(last[f"q_layer{layer}"]) / float(last[f"p_layer{layer}"])
        # q = s1 - s2, p = (s1 + s2) / 2 (3.1, 3.3): q/p = 2 sin(phi mobilised)
        print(f"layer {layer}: max q/p {qp:.3f} (phi_mob {math.degrees(math.asin(min(1, qp / 2))):.1f} "
              f"deg) at {float(best['slope_angle_deg']):.1f} deg (p {float(best[f'p_layer{layer}']):.0f} "
              f"Pa); at {float(last['slope_angle_deg']):.0f} deg q/p {qe:.3f} "
              f"(phi_mob {math.degrees(math.asin(min(1, qe / 2))):.1f} deg)")
    mpath = os.path.join(run, "meso.csv")
    if os.path.exists(mpath):
        ms = rows(mpath)
        for a in (0.5, 20, t):
            r = at_angle(ms, "loading", a)
            fr = [float(r[k]) for k in ("L3_per_grain", "L4_per_grain", "L5_per_grain",
                                        "L6plus_per_grain")]
            tot = sum(fr)
            print(f"loops per grain at {float(r['loading']):.1f} deg: L3 {fr[0]:.3f} L4 {fr[1]:.3f} "
                  f"L5 {fr[2]:.3f} L6+ {fr[3]:.3f}; fractions "
                  + " / ".join(f"{100 * x / tot:.1f}" for x in fr) + " %")
    lpath = os.path.join(run, "meso_lifespans.json")
    if os.path.exists(lpath):
        for tab in json.load(open(lpath)):
            print(f"lifespans of the {tab['loops']} loops alive at {tab['reference']:.1f} deg: "
                  f"median birth {tab['median_birth']:.2f} deg, median death "
                  f"{tab['median_death']:.2f} deg, {tab['alive_at_end']} alive at the end")


if __name__ == "__main__":
    main(sys.argv[1])
