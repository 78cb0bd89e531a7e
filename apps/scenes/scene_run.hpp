// What every DEM scene shares around its physics: the output folder, resume from a
// checkpoint, the timeseries, snapshots, periodic checkpoints, the progress line, SIGINT /
// SIGTERM (checkpoint and exit 3), blow-up (exit 4), the resumable preparation protocol and
// the prepared-sample file of --sample.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "apps/parameters.hpp"
#include "apps/plots.hpp"
#include "apps/run_directory.hpp"
#include "dem/io/checkpoint.hpp"
#include "dem/io/output.hpp"
#include "dem/preparation.hpp"

namespace mesogran::app {

struct RunOptions {
  std::string out_dir = "out";
  std::string resume_dir;  // continue the run checkpointed there
  std::string sample_file; // prepared sample: loaded if it exists, else written after preparation
  bool progress = true;
  int threads = 0; // OpenMP threads; 0: 1 for a new run, the checkpoint's for --resume
};

// Sections every scene has: the preparation protocol (§4.1.1, §5.1.1, §5.1.3).
// damping and unbalanced are the defaults of the preparation's damping and equilibrium criterion.
void declare_preparation(dealii::ParameterHandler& ph, bool deposition,
                         const char* damping = "0.05", const char* unbalanced = "1e-5",
                         const char* max_steps = "2000000");
// The protocol from the Preparation section; validates every value.
dem::PreparationSpec preparation_spec(const SceneParameters& prm, bool deposition, double density,
                                      dem::MassModel model);

class SceneRun {
public:
  // Opens (or, on resume, reopens) the output folder and writes DIR/parameters.prm; on resume
  // replaces sim and scene by the checkpoint.
  SceneRun(const SceneParameters& prm, const RunOptions& opt, dem::Simulation& sim,
           io::SceneState& scene, const std::vector<std::string>& columns);
  bool resumed() const { return resumed_; }
  const std::string& dir() const { return run_.path(); }
  std::string file(const std::string& name) const { return run_.file(name); }

  void row(const std::vector<double>& values) { ts_->row(values); }
  void snapshot();
  void checkpoint();

  // Preparation inside the loop: its state is kept in the scene map across checkpoints.
  void start_preparation(const dem::PreparationSpec& spec);
  // One step of it; true once prepared (then prints porosity and coordination and saves the
  // sample to DIR/sample.h5 and to the --sample file).
  bool advance_preparation();
  const dem::PreparationState& preparation() const { return prep_; }
  // Loads the --sample file into sim if it exists; true then (preparation skipped).
  bool load_sample(const std::string& kind);

  // Runs step() until it returns false: checkpoints and snapshots at their intervals,
  // progress, stop on a signal. Returns the exit code (0 done, 3 interrupted, 4 blow-up).
  int loop(const std::function<bool()>& step, const std::function<double()>& fraction,
           const std::function<std::string()>& phase);
  // Final snapshot and checkpoint, plots, status "completed".
  void complete(const std::vector<PlotSpec>& plots);

private:
  void save_preparation_state();
  const SceneParameters& prm_;
  RunOptions opt_;
  dem::Simulation& sim_;
  io::SceneState& scene_;
  RunDirectory run_;
  bool resumed_ = false;
  std::vector<std::string> columns_;
  std::unique_ptr<io::TimeSeries> ts_;
  std::unique_ptr<io::SnapshotSeries> snaps_;
  long snap_every_ = 0, ckpt_every_ = 0;
  dem::PreparationSpec spec_;
  dem::PreparationState prep_;
};

// Mean grain diameter, m.
double mean_diameter(const dem::Grains& g);

} // namespace mesogran::app
