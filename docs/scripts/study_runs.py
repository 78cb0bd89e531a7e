"""What the docs scripts share about a `mesogran localisation` --fields folder (no packages)."""


def name(run):
    """The stem of a run's point-field CSV in the study folder (apps/localisation_study.cpp run_tag)."""
    if run["model"] == "classical":
        return "classical_%d" % run["cells_x"]
    return "second_gradient_D%d_%d" % (round(run["modulus_N"]), run["cells_x"])
