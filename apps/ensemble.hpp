// `mesogran ensemble SCENE --seeds N`: one scene over N seeds of its sample, one process per
// core; ensemble.json holds the mean and standard deviation of every summary number, and
// ensemble_overlay.png the curves of all seeds (issue 17: a result must not rest on one seed).
#pragma once

#include <string>
#include <vector>

namespace mesogran::app {

struct EnsembleOptions {
  std::string scene;            // scene file ("" : the built-in default of `type`)
  std::string type = "biaxial"; // scene type when no file is given (biaxial, tilt)
  int seeds = 5;                // runs, with Sample/Seed = first_seed, first_seed + 1, ...
  long first_seed = 1;
  int jobs = 0;                  // processes at once (0: the machine's cores)
  std::string out = "ensemble";  // folder: one run folder per seed (seed_<S>) and the results
  std::vector<std::string> sets; // --set overrides passed to every run
  bool resume = false;           // continue: completed seeds are kept, the others resumed
};

// Runs the seeds (this program, `run`, one thread each), then writes OUT/ensemble.json,
// OUT/ensemble_runs.csv and the overlay; returns 0 only if every seed completed.
int run_ensemble(const EnsembleOptions& options);

// Mean, sample standard deviation (n - 1), minimum and maximum of values (n >= 1).
struct Scatter {
  double mean = 0, std = 0, min = 0, max = 0;
  std::size_t n = 0;
};
Scatter scatter(const std::vector<double>& values);

} // namespace mesogran::app
