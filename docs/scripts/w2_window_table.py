#!/usr/bin/env python3
"""Where and when W2 first vanishes in localisation studies (`mesogran localisation`), read per
step and over windows of the platen's travel (`w2_window` in study.json), beside null models.

usage: w2_window_table.py STUDY_DIR...   (numpy: apt-get install python3-numpy; setup.sh does
not, the build and tests need none of the docs scripts)

For each run: the first step and the first window with a point of W2 < 0 (strain, stress in % of
the peak, windows before the peak), and the first step with a point of meso (Weber) W2 < 0; the area fraction with W2 <= 0 per step and per window,
before and after the switch to path control; and two null models. Random places: the share of
the sample as close to the band's line as the first point (its chance to fall that close), and
the band's share of the area against that of each window's W2 <= 0 points. Random windows:
a first window drawn uniformly among the windows up to the peak falls k or fewer windows before
it with chance (k + 1) / (windows up to the peak).
"""
import json
import sys

import numpy as np


def mean_after(values, steps, first):
    """Mean of values over the entries whose step is at or after `first` (nan if none)."""
    v = [x for x, k in zip(values, steps) if k >= first]
    return float(np.mean(v)) if v else float("nan")


def run_lines(study, r):
    peak = r["peak_stress_Pa"]
    w = r.get("w2_window")
    if w is None:
        return ["%s: no w2_window (a study from before it)" % study]
    steps = list(range(len(r["strain"])))
    switch = r["first_controlled_step"] if r["first_controlled_step"] > 0 else len(steps)
    per_step, per_window = r["w2_negative_area_fraction"], w["negative_area_fraction"]
    out = ["%s, %d x %d, D = %g N: peak %.2f kPa at %.2f %% (step %d), path control from step %d"
           % (study, r["cells_x"], r["cells_y"], r["modulus_N"], peak / 1e3,
              100 * r["peak_strain"], w["peak_step"], switch)]
    f = r["first_w2_negative"]
    if f["step"] >= 0:
        out.append("  first step with W2 < 0: %d, %.2f %% strain, %.1f %% of the peak stress, "
                   "%.4f m from the band (area share as close %.2f)"
                   % (f["step"], 100 * f["strain"], 100 * f["stress_Pa"] / peak,
                      f["distance_to_band_across_m"], f.get("area_share_as_close", -1)))
    m = r.get("meso_w2", {}).get("first_negative", {"step": -1})
    if m["step"] >= 0:
        out.append("  first step with meso (Weber) W2 < 0: %d, %.2f %% strain, %.1f %% of the peak "
                   "stress, at (%.4f, %.4f) m, %.4f m from the band (area share as close %.2f)"
                   % (m["step"], 100 * m["strain"], 100 * m["stress_Pa"] / peak, m["x_m"],
                      m["y_m"], m["distance_to_band_across_m"], m["area_share_as_close"]))
    g = w["first_negative"]
    if g["window"] >= 0:
        k = w["windows_to_peak"] - 1 - g["window"]  # windows before the peak's
        chance = (k + 1) / w["windows_to_peak"] if k >= 0 else float("nan")
        out.append("  first window with W2 < 0: %d of %d up to the peak (%s), step %d, %.2f %% "
                   "strain, %.1f %% of the peak stress, at (%.4f, %.4f) m, %.4f m from the band "
                   "(area share as close %.2f); %d points W2 <= 0, %.2f of their area in the band "
                   "(the band's share of the area %.2f)"
                   % (g["window"], w["windows_to_peak"],
                      "%d windows before it, a random window's chance %.2f" % (k, chance)
                      if k >= 0 else "after it",
                      g["step"], 100 * g["strain"], 100 * g["stress_Pa"] / peak, g["x_m"],
                      g["y_m"], g["distance_to_band_across_m"], g["area_share_as_close"],
                      g["negative_points"], g["negative_area_share_in_band"],
                      w["band_area_share"]))
    else:
        out.append("  no window with W2 < 0")
    out.append("  W2 <= 0 area, mean per step / per window (window %.2f %% of travel): before the "
               "switch %.3f / %.3f, from it on %.3f / %.3f; windows %d, steps %d"
               % (100 * w["travel_over_height"],
                  float(np.mean(per_step[1:switch])) if switch > 1 else float("nan"),
                  float(np.mean([x for x, k in zip(per_window, w["step"]) if k < switch]
                                or [float("nan")])),
                  mean_after(per_step, steps, switch), mean_after(per_window, w["step"], switch),
                  len(per_window), len(steps) - 1))
    inband = w.get("negative_area_share_in_band", [])
    if inband:
        after = [x for x, k in zip(inband, w["step"]) if k > w["peak_step"] and x >= 0]
        before = [x for x, k in zip(inband, w["step"]) if k <= w["peak_step"] and x >= 0]
        out.append("  share of the W2 <= 0 area in the band (its share of the area %.2f): windows "
                   "up to the peak %s, after it %s"
                   % (w["band_area_share"],
                      "%.2f +- %.2f (%d)" % (np.mean(before), np.std(before), len(before))
                      if before else "none",
                      "%.2f +- %.2f (%d)" % (np.mean(after), np.std(after), len(after))
                      if after else "none"))
    meso = r.get("meso_w2", {}).get("negative_area_fraction", [])
    if meso:
        out.append("  meso W2 <= 0 area, mean per step: before the switch %.3f, from it on %.3f"
                   % (float(np.mean(meso[1:switch])) if switch > 1 else float("nan"),
                      mean_after(meso, steps, switch)))
    out.append("  per window: " + " ".join("%d:%.2f" % (k, x)
                                          for k, x in zip(w["step"], per_window)))
    return out


def main(studies):
    if not studies:
        sys.exit(__doc__)
    for study in studies:
        j = json.load(open(study + "/study.json"))
        for r in j["runs"]:
            print("\n".join(run_lines(study, r)))


if __name__ == "__main__":
    main(sys.argv[1:])
