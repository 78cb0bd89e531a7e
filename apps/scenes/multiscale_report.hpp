// The report of a multiscale run (multiscale_report.json and its plots): the failure load of
// a followed path, where macro and meso W2 first vanish, the correlations over independent
// REVs and the REV cost.
#pragma once

#include <mpi.h>

#include <nlohmann/json.hpp>

#include <vector>

#include "apps/scenes/continuum_run.hpp"
#include "apps/scenes/multiscale_input.hpp"
#include "apps/scenes/multiscale_outputs.hpp"
#include "fem/load_stepping.hpp"

namespace mesogran::app {

// The REV cost of the run: totals for the report, per step for the medians.
struct RevCost {
  double seconds = 0;
  long calls = 0;
  std::vector<double> step_seconds, ms_per_call;
  // A committed step: secs of REV time over calls REV calls, step_seconds of wall time.
  void add(double secs, long n, double step_secs) {
    seconds += secs, calls += n;
    step_seconds.push_back(step_secs);
    if (n > 0) ms_per_call.push_back(1e3 * secs / static_cast<double>(n));
  }
};

// The macro vs meso W2 report, gathered on rank 0 (a collective call), then the plots.
void write_report(const SceneParameters& prm, const MultiscaleInput& in, ContinuumRun& run,
                  const fem::LoadStepper& stepper, const W2Record& record, const RevCost& cost,
                  const nlohmann::json& rebalances, double rank_seconds_here,
                  const nlohmann::json& facts, MPI_Comm comm, double seconds);

} // namespace mesogran::app
