#!/usr/bin/env python3
"""The rows of docs/multiscale.md's resolved-band table (numpy: apt-get install python3-numpy):
for each run of biaxial localisation studies, the peak, the axial stress at 2.5-4.5 % strain,
and the width of its shear band measured on a profile normal to the band, for runs where the
study's row-by-row measure is thrown by a hot spot where the band ends (an REV band meeting a
platen corner).

Usage: python3 docs/scripts/band_table.py STUDY_DIR [STUDY_DIR ...]
STUDY_DIR: the --fields folder of a biaxial `mesogran localisation` study (study.json and each
run's point field, x_m, y_m, shear_strain, growth_since_peak).

The band's line is the straight line across the sample, at 15-75 degrees to the horizontal,
along which the strain grown since the peak has the largest mean (over the points within a
twentieth of the sample's width of it), among the lines at least as long in the sample as its
width (a short line through a corner's hot spot does not count); its profile is that field averaged over bins of distance from the
line (bins of a twentieth of the width over the fitted line's central 60 %, so that neither its
ends at the sides nor a corner's hot spot weigh in), and its width the full width at half that
profile's maximum, normal to the band. Prints per run the angle, the width, the profile's
peak, and how far from the line the first point with W2 < 0 was; for a mesh run with several
REV libraries (studies with another REV/Seed), the mean and standard deviation over them.
For each REV library run on several meshes, the difference between its two finest meshes, and
that difference's mean and standard deviation over the libraries. Studies since the band_across entry of study.json (the same measure in C++, fem/band_profile.hpp)
print that beside it.
"""
import json
import sys

import numpy as np

from study_runs import name


def best_line(x, y, g, width, height):
    best = (-1.0, 0.0, 0.0, 0.0)
    band = 0.1 * width
    fewest = 0.9 * len(x) * band / height  # the points of a strip as long as the width
    for deg in np.arange(15.0, 75.01, 0.5):
        for sign in (1.0, -1.0):
            n = axes((0, deg, sign, 0))[1]
            d = x * n[0] + y * n[1]
            for c in np.linspace(d.min(), d.max(), 200):
                near = np.abs(d - c) < band / 2
                if near.sum() < fewest:
                    continue
                m = g[near].mean()
                if m > best[0]:
                    best = (m, deg, sign, c)
    return best


def axes(line):
    """The line's unit direction and unit normal."""
    t = np.radians(line[1])
    return np.array([np.cos(t) * line[2], np.sin(t)]), np.array([-np.sin(t) * line[2], np.cos(t)])


def profile(x, y, g, width, line):
    c = line[3]
    u, n = axes(line)
    d = x * n[0] + y * n[1] - c
    s = x * u[0] + y * u[1]
    on = np.abs(d) < 0.05 * width
    lo, hi = s[on].min(), s[on].max()
    mid = (s > lo + 0.2 * (hi - lo)) & (s < hi - 0.2 * (hi - lo))
    bin_width = width / 20
    edges = np.arange(-0.5 * width, 0.5 * width + 1e-12, bin_width)
    centres, values = [], []
    for a, b in zip(edges[:-1], edges[1:]):
        sel = mid & (d >= a) & (d < b)
        if sel.sum() >= 3:
            centres.append(0.5 * (a + b)), values.append(g[sel].mean())
    return np.array(centres), np.array(values)


def half_width(c, v):
    top = int(np.argmax(v))
    half = 0.5 * v[top]
    lo = top
    while lo > 0 and v[lo - 1] >= half:
        lo -= 1
    hi = top
    while hi + 1 < len(v) and v[hi + 1] >= half:
        hi += 1
    if lo == 0 or hi + 1 == len(v):
        return float("nan")  # the profile does not fall to half on both sides: no band
    left = c[lo - 1] + (half - v[lo - 1]) / (v[lo] - v[lo - 1]) * (c[lo] - c[lo - 1])
    right = c[hi] + (v[hi] - half) / (v[hi] - v[hi + 1]) * (c[hi + 1] - c[hi])
    return right - left


STRAINS = (0.025, 0.03, 0.035, 0.04, 0.045)


def stresses(r):
    """Axial stress (kPa) where the strain first reaches each of STRAINS (nan: not reached)."""
    e, s = np.array(r["strain"]), np.array(r["stress_Pa"]) / 1e3
    out = []
    for t in STRAINS:
        k = int(np.argmax(e >= t))
        f = (t - e[k - 1]) / (e[k] - e[k - 1]) if e[k] >= t else float("nan")
        out.append(s[k - 1] + f * (s[k] - s[k - 1]))
    return out


def curve(r):
    return ["%.1f %%: %.1f" % (100 * t, v) for t, v in zip(STRAINS, stresses(r))]


def main(studies):
    if not studies:
        sys.exit(__doc__)
    groups, by_draw = {}, {}
    for study in studies:
        j = json.load(open(study + "/study.json"))
        width, height = j["setup"]["width_m"], j["setup"]["height_m"]
        for r in j["runs"]:
            d = np.loadtxt("%s/%s.csv" % (study, name(r)), delimiter=",", skiprows=1)
            x, y, g = d[:, 0], d[:, 1], d[:, 3]
            line = best_line(x, y, g, width, height)
            c, v = profile(x, y, g, width, line)
            n = axes(line)[1]
            w = half_width(c, v)
            w2 = r.get("first_w2_negative", {})
            where = ""
            if "x_m" in w2:
                where = ", first W2 < 0 at (%.4f, %.4f) m, %.4f m from the line" % (
                    w2["x_m"], w2["y_m"], abs(w2["x_m"] * n[0] + w2["y_m"] * n[1] - line[3]))
            print("%s %dx%d: angle %.1f deg (%s), width %.4f m (%.2f cells), profile peak %.4f%s"
                  % (study, r["cells_x"], r["cells_y"], line[1],
                     "rising to the right" if line[2] > 0 else "rising to the left",
                     w, w / (width / r["cells_x"]), v.max(), where))
            if "band_across" in r:  # the study's own reading of the same (fem/band_profile.hpp)
                a = r["band_across"]
                print("  the study's band_across: width %.4f m at %.1f deg (%s)"
                      % (a["width_m"], a["angle_deg"], a["rises"]))
            print("  profile (m: growth) " + " ".join("%.4f:%.3f" % p for p in zip(c, v)))
            print("  curve: peak %.2f kPa at %.2f %%, at twice its strain %.1f kPa; at %s"
                  % (r["peak_stress_Pa"] / 1e3, 100 * r["peak_strain"],
                     r["stress_at_twice_peak_strain_Pa"] / 1e3, ", ".join(curve(r))))
            print("  %d steps, %d Newton iterations, %.0f s" % (len(r["strain"]) - 1,
                                                              r["newton_iterations"], r["seconds"]))
            values = [r["peak_stress_Pa"] / 1e3, r["stress_at_twice_peak_strain_Pa"] / 1e3]
            values += stresses(r) + [1e3 * w]
            groups.setdefault((r["cells_x"], r["modulus_N"]), []).append(values)
            by_draw.setdefault((seed(j), r["modulus_N"]), {})[r["cells_x"]] = values
    names = ["peak", "at twice the peak strain"] + ["at %.1f %%" % (100 * t) for t in STRAINS]
    for (cells, modulus), runs in groups.items():
        if len(runs) < 2:
            continue
        a = np.array(runs)
        m, sd = a.mean(axis=0), a.std(axis=0, ddof=1)
        bands = a[np.isfinite(a[:, -1]), -1]
        print("%d cells, D = %g N, %d libraries, mean +- sd: " % (cells, modulus, len(runs))
              + ", ".join("%s %.1f +- %.1f kPa" % (n, x, y) for n, x, y in zip(names, m, sd))
              + ", band %.1f +- %.1f mm (%d with a band)"
              % (bands.mean(), bands.std(ddof=1) if len(bands) > 1 else 0, len(bands)))

    paired(by_draw, names)


def seed(study):
    """The study's REV/Seed (its --rev-set, else the scene's default, 1)."""
    for entry in study["setup"].get("rev_sets", []):
        key, _, value = entry.partition("=")
        if key.strip() == "REV/Seed":
            return int(value)
    return 1


def paired(by_draw, names):
    """For each REV library run on several meshes: the two finest meshes' difference (finer
    minus coarser, % of the coarser), so that the mesh's part is read on one draw; then its mean
    and standard deviation over the libraries."""
    diffs = []
    for (draw, modulus), meshes in sorted(by_draw.items()):
        if len(meshes) < 2:
            continue
        coarse, fine = sorted(meshes)[-2:]
        a, b = np.array(meshes[coarse][:-1]), np.array(meshes[fine][:-1])
        d = 100 * (b - a) / a
        diffs.append(d)
        print("REV/Seed=%d, D = %g N, %d vs %d cells (%%): " % (draw, modulus, fine, coarse)
              + ", ".join("%s %+.1f" % (n, x) for n, x in zip(names, d)))
    if len(diffs) > 1:
        a = np.array(diffs)
        print("over %d libraries, mean +- sd (%%): " % len(diffs)
              + ", ".join("%s %+.1f +- %.1f" % (n, x, y)
                          for n, x, y in zip(names, a.mean(axis=0), a.std(axis=0, ddof=1))))


if __name__ == "__main__":
    main(sys.argv[1:])
