#!/usr/bin/env python3
"""Summary statistics of a run's meso.csv, as quoted in docs/meso.md (standard library only).

Usage: python3 docs/scripts/meso_stats.py RUN_DIR
Prints: the increment in steps; per weighted meso W2 the share of positive rows, the median
ratio to |macro W2| and the correlation with the mean grain kinetic energy; the normalised W2
medians; the residues (Weber against Bagi); the weighted meso-stresses over the macro stress
past 2 % of loading (Fig. 4.24); the loop orders past 1.5 % (Fig. 4.4); the rearrangement time
and the mean total kinetic energy past 15 % (Table 4.3); from timeseries.csv (biaxial), the mean
kinetic energy past 15 % of axial strain and the rows and runs of rows above 5 x it (Table 4.4).
"""
import csv
import os
import statistics as st
import sys


def main(run):
    if os.path.exists(run + "/meso.csv"):
        meso(run)
    events(run)


def meso(run):
    rows = list(csv.DictReader(open(run + "/meso.csv")))

    def col(n, rs=rows):
        return [float(r[n]) for r in rs]

    def corr(a, b):
        ma, mb = sum(a) / len(a), sum(b) / len(b)
        sa = sum((x - ma) ** 2 for x in a) ** 0.5
        sb = sum((y - mb) ** 2 for y in b) ** 0.5
        return sum((x - ma) * (y - mb) for x, y in zip(a, b)) / (sa * sb)

    def pct(x, p):
        s = sorted(x)
        return s[min(len(s) - 1, int(p / 100 * len(s)))]

    print(len(rows), "rows; increment steps median", st.median(col("increment_steps")))
    mac, ek = col("W2_macro"), col("grain_kinetic_mean")
    for w in ["W2_grain_avg", "W2_weber", "W2_bagi"]:
        x = col(w)
        ratio = st.median([a / abs(b) for a, b in zip(x, mac) if b != 0])
        print(w, "positive %.1f%%" % (100 * sum(v > 0 for v in x) / len(x)),
              "median/|macro| %.1f" % ratio, "corr Ek %.2f" % corr(x, ek))
    print("macro positive %.1f%%" % (100 * sum(v > 0 for v in mac) / len(mac)))
    for w in ["W2_macro_normalised", "W2_grain_normalised", "W2_weber_normalised",
              "W2_bagi_normalised"]:
        print(w, "median %.3f" % st.median(col(w)))
    rw, rb = col("residue_weber"), col("residue_bagi")
    print("residue medians weber %.4g bagi %.4g; bagi/weber median %.4f; weber smaller in %.1f%%"
          % (st.median(rw), st.median(rb), st.median([b / a for a, b in zip(rw, rb) if a]),
             100 * sum(a < b for a, b in zip(rw, rb)) / len(rw)))
    ld = col("loading")
    sel = [r for r, l in zip(rows, ld) if l > 0.02]
    if sel:
        my = col("sigma_macro_yy", sel)
        for s in ["grain", "weber", "bagi", "weber_struct", "bagi_struct"]:
            r = [a / b for a, b in zip(col("sigma_%s_yy" % s, sel), my)]
            print("sigma_%s_yy/macro median %.3f (1-99%%: %.3f-%.3f)"
                  % (s, st.median(r), pct(r, 1), pct(r, 99)))
    sel = [r for r, l in zip(rows, ld) if l > 0.015]
    for c in ["L3_percent", "L4_percent", "L5_percent", "L6plus_percent"]:
        if sel:
            print(c, "%.1f" % (sum(col(c, sel)) / len(sel)))
    sel = [r for r, l in zip(rows, ld) if l > 0.15]
    if sel:
        print("rows past 15 %%: %d; t_r median %.4g s; mean kinetic_total %.4g J"
              % (len(sel), st.median(col("rearrangement_time", sel)),
                 sum(col("kinetic_total", sel)) / len(sel)))


def events(run):
    ts = [r for r in csv.DictReader(open(run + "/timeseries.csv")) if r.get("phase") == "1"]
    crit = [r for r in ts if float(r.get("axial_strain", "nan")) >= 0.15]
    if crit:
        mean = sum(float(r["kinetic_energy"]) for r in crit) / len(crit)
        above = runs = 0
        prev = False
        for r in ts:
            a = float(r["kinetic_energy"]) > 5 * mean
            above += a
            runs += a and not prev
            prev = a
        print("timeseries: mean kinetic energy past 15 %%: %.4g J; rows above 5 x: %d, runs: %d"
              % (mean, above, runs))


if __name__ == "__main__":
    main(sys.argv[1])
