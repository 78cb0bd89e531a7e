#!/usr/bin/env python3
"""The slope-study table of docs/multiscale.md (no packages).

Usage: python3 docs/scripts/slope_table.py DIR [DIR ...]
DIR: a --fields folder of `mesogran localisation --geometry slope` (its study.json, or for an
interrupted study the finished runs in its checkpoint/ folder). One row
per run: model and mesh, Gauss points (REVs with --rev-scene), the first limit point (gravity
factor, crest displacement), the factor at twice that displacement, where the run ended and
why, the first step of the arc-length path with macro and meso W2 <= 0 (its factor, over the
peak's, and its place), the vertical equilibrium misfit, Newton iterations and wall time.
A second table: the gravity factor where the crest first reaches each of CREST mm (linear
between steps; the path is compared at the same displacement, not at its largest step, whose
place depends on the step size), the largest factor of the path (with REVs a first limit
point can be a dip within the noise), the steps the noise criterion accepted (runs since
the acceptance record) and the largest stabilisation share of a step (Solver/Stabilisation)
up to the largest factor and after it.
"""
import glob
import json
import os
import sys

CREST_MM = (13, 15, 18, 21, 24, 30, 35, 40)


def runs_of(d):
    """A study's runs: study.json's, or an interrupted study's finished ones."""
    path = os.path.join(d, "study.json")
    if os.path.exists(path):
        return json.load(open(path))["runs"]
    done = [json.load(open(f)) for f in sorted(glob.glob(os.path.join(d, "checkpoint", "*.json")))]
    return [r for r in done if "model" in r]


def first(event, run):
    """The event's factor over the peak's (over the largest factor without a limit point)."""
    if event is None:
        return "not recorded"  # a study before the W2 record (14e904b)
    if event["step"] < 0:
        return "none"
    peak = run["peak_gravity_factor"]
    ref, what = (peak, "peak") if peak > 0 else (max(run["gravity_factor"]), "largest")
    return "%.1f g (%.3f of %s) at (%.2f, %.2f) m" % (event["gravity_factor"],
                                                     event["gravity_factor"] / ref, what,
                                                     event["x_m"], event["y_m"])


def main(dirs):
    print("| run | model | cells/height | points | peak [g] | crest at peak [mm] | at 2x crest [g] "
          "| end crest [mm] | first macro W2 <= 0 | first meso W2 <= 0 | equilibrium misfit "
          "| iterations | time [s] | stopped |")
    print("|" + "---|" * 14)
    for d in dirs:
        for r in runs_of(d):
            model = ("classical" if r["model"] == "classical"
                     else "SG, D = %g N (l = %.1f mm)" % (r["modulus_N"],
                                                          1e3 * r["internal_length_m"]))
            peak = r["peak_gravity_factor"]
            twice = r["gravity_factor_at_twice_peak_displacement"]
            reached = peak > 0 and r["end_crest_displacement_m"] >= 2 * r["crest_displacement_at_peak_m"]
            print("| %s | %s | %d | %d | %s | %s | %s | %.1f | %s | %s | %.1e | %d | %.0f | %s |" % (
                os.path.basename(os.path.normpath(d)), model, r["cells_per_height"],
                9 * r["cells"], "%.2f" % peak if peak > 0 else "no limit point",
                "%.1f" % (1e3 * r["crest_displacement_at_peak_m"]) if peak > 0 else "-",
                "%.2f" % twice if reached else "not reached",
                1e3 * r["end_crest_displacement_m"], first(r.get("first_w2_negative"), r),
                first(r.get("first_meso_w2_negative"), r) if r.get("meso_w2_min_normalised", [0]) else "-",
                r.get("vertical_equilibrium_misfit", float("nan")), r["newton_iterations"], r["seconds"],
                r["stopped"] or "twice the peak displacement"))

    print()
    print("| run | cells/height | " + " | ".join("%g mm" % c for c in CREST_MM)
          + " | largest [g] (crest [mm]) | steps at the noise floor | stabilisation share, to / after the largest |")
    print("|" + "---|" * (len(CREST_MM) + 5))
    for d in dirs:
        for r in runs_of(d):
            load = r["gravity_factor"]
            k = max(range(len(load)), key=lambda i: load[i])
            print("| %s | %d | %s | %.2f (%.1f) | %s | %s |" % (
                os.path.basename(os.path.normpath(d)), r["cells_per_height"],
                " | ".join(at_crest(r, 1e-3 * c) for c in CREST_MM), load[k],
                1e3 * r["crest_displacement_m"][k], noise_steps(r), shares(r, k)))


def at_crest(run, u):
    """The gravity factor where the crest first reaches u (m), linear between steps."""
    load, crest = run["gravity_factor"], run["crest_displacement_m"]
    for k in range(1, len(crest)):
        if crest[k - 1] < u <= crest[k]:
            t = (u - crest[k - 1]) / (crest[k] - crest[k - 1])
            return "%.2f" % (load[k - 1] + t * (load[k] - load[k - 1]))
    return "-"


def noise_steps(run):
    """Steps accepted by the noise criterion, of all (not recorded before the record)."""
    flags = run.get("step_accepted_at_noise_floor")
    if flags is None:
        return "not recorded"
    return "%d of %d" % (sum(1 for f in flags if f), len(flags))


def shares(run, k):
    """The largest stabilisation share up to step k and after it ("-": off or not recorded)."""
    share = run.get("step_stabilisation_share")
    if not share or not any(share):
        return "-"
    after = max(share[k + 1:]) if k + 1 < len(share) else 0.0
    return "%.1e / %.1e" % (max(share[:k + 1]), after)


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])
