// `mesogran rev-study`: how large an REV must be. For each size, several independently
// prepared samples (seeds) follow the same strain path (Guo & Zhao's REV parameters, a hold
// after every increment); the study prints, per size, the scatter of the final stress over the
// seeds, its error against the largest size's mean (after the first increment, nearly elastic,
// and at the end of the path), and the run time per REV call.
#pragma once

#include <string>
#include <vector>

namespace mesogran::app {

struct RevStudyOptions {
  std::vector<long> sizes{100, 200, 400, 800, 1600};
  int seeds = 4;
  int increments = 10;     // strain increments of the path
  double axial = -1e-3;    // eps_yy per increment (compression)
  double lateral = 4e-4;   // eps_xx per increment
  long relax_steps = 2000; // hold after each increment (stress-steady criterion 1e-3)
  std::string library;     // prepared samples (empty: the multiscale default folder)
};

// Runs the study; returns the table as JSON text (and prints a human table on stderr).
std::string run_rev_study(const RevStudyOptions& options);

} // namespace mesogran::app
