"""What the docs scripts share about a `mesogran localisation` --fields folder (no packages)."""
import math


def name(run):
    """The stem of a run's point-field CSV in the study folder (apps/localisation_study.cpp run_tag)."""
    if run["model"] == "classical":
        return "classical_%d" % run["cells_x"]
    return "second_gradient_D%d_%d" % (round(run["modulus_N"]), run["cells_x"])


def band_distance(band, x, y):
    """Distance (m) of points (numbers or numpy arrays) from a run's band_across centre line:
    |n . (x, y) - offset| with n = (-sin a s, cos a), s = 1 rising right (fem/band_profile.hpp)."""
    t = math.radians(band["angle_deg"])
    s = 1.0 if band["rises"] == "right" else -1.0
    return abs(-math.sin(t) * s * x + math.cos(t) * y - band["offset_m"])
