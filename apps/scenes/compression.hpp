// The default scene: a box sample prepared by isotropic servo compression to a confining
// pressure, then compressed axially at constant strain rate with servo lateral walls.
#pragma once

#include <deal.II/base/parameter_handler.h>

#include <string>

#include "apps/parameters.hpp"

namespace mesogran::app {

struct RunOptions {
  std::string out_dir = "out";
  std::string resume_dir; // continue the run checkpointed there
  bool progress = true;
  int threads = 0; // OpenMP threads; 0: 1 for a new run, the checkpoint's for --resume
};

void declare_compression(dealii::ParameterHandler& ph);
// Runs the scene; returns the process exit code (0 completed, 3 interrupted, 4 blow-up).
int run_compression(const SceneParameters& prm, const RunOptions& options);

} // namespace mesogran::app
