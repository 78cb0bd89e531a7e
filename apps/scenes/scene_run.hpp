// What every DEM scene shares around its physics: the output folder, resume from a
// checkpoint, the timeseries, snapshots, periodic checkpoints, the progress line, SIGINT /
// SIGTERM (checkpoint and exit 3), blow-up (exit 4), the resumable preparation protocol and
// the prepared-sample file of --sample.
#pragma once

#include <nlohmann/json.hpp>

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
  bool overwrite = false;  // --overwrite: an earlier run in out_dir is cleared first
  bool check_only = false; // --check: validate every input, write nothing
  int threads = 0;         // OpenMP threads; 0: 1 for a new run, the checkpoint's for --resume
  // --set on --resume: "Subsection/Key: old -> new", recorded in parameters.prm.
  std::vector<std::string> resume_changes;
  bool extend = false; // --resume of a completed continuum run to a later end of its loading
  FolderUse folder_use() const {
    return !resume_dir.empty() ? (extend ? FolderUse::kExtend : FolderUse::kResume)
                               : (overwrite ? FolderUse::kOverwrite : FolderUse::kNew);
  }
  const std::string& dir() const { return resume_dir.empty() ? out_dir : resume_dir; }
};

// DIR/parameters.prm: the effective parameters, after the history of the changes made on
// resume (kept from the previous file, plus this resume's at step).
std::string parameters_text(const SceneParameters& prm, const RunOptions& opt, long step);

// "mesogran 0.1.0, commit ..., compiler, flags": the build that made a result.
std::string build_line();
// j["build"]: version, commit, compiler and floating-point flags of this build.
void describe_build(nlohmann::json& j);

// Entries a --set may change on --resume (end of the loading, output intervals).
bool may_change_on_resume(const std::string& path);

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
  // Validates what the run reads, touching nothing: on resume, replaces sim and scene by the
  // checkpoint (InputError if it is missing or corrupt); otherwise reads the --sample file if
  // it exists and checks it against the scene (sample_kind "a wall box" or "periodic-x").
  SceneRun(const SceneParameters& prm, const RunOptions& opt, dem::Simulation& sim,
           io::SceneState& scene, const std::vector<std::string>& columns,
           const std::string& sample_kind);
  // Takes the output folder (refusals: RunDirectory), writes DIR/parameters.prm and opens
  // the timeseries and the snapshots.
  void open();
  bool resumed() const { return resumed_; }
  const std::string& dir() const { return run_->path(); }
  std::string file(const std::string& name) const { return run_->file(name); }

  // Appends a row of timeseries.csv, filled by column name.
  void row(const io::Row& r) { ts_->row(r); }
  // More state written into every checkpoint (the meso recorder's).
  void add_checkpoint_state(std::function<void(io::H5File&)> f) { extra_ = std::move(f); }
  // Called first by every checkpoint (an analysis on another thread settles there).
  void before_checkpoint(std::function<void()> f) { before_ = std::move(f); }
  // The checkpoint a resumed run started from ("" for a new run).
  std::string resumed_checkpoint() const {
    return resumed_ ? file("checkpoint.h5") : std::string();
  }
  void snapshot();
  void checkpoint();

  // Preparation inside the loop: its state is kept in the scene map across checkpoints.
  void start_preparation(const dem::PreparationSpec& spec);
  // One step of it; true once prepared (then prints porosity and coordination and saves the
  // sample to DIR/sample.h5 and to the --sample file).
  bool advance_preparation();
  const dem::PreparationState& preparation() const { return prep_; }
  // Why the prepared sample is not the one the scene asked for ("" if it is); non-empty only
  // when Preparation/Accept invalid sample let the run go on.
  std::string invalid_reason() const;
  // Puts the --sample read by the constructor into sim; true then (preparation skipped).
  bool load_sample();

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
  std::unique_ptr<RunDirectory> run_;
  std::unique_ptr<dem::Simulation> sample_; // the --sample, read and checked
  bool resumed_ = false;
  std::vector<std::string> columns_;
  std::unique_ptr<io::TimeSeries> ts_;
  std::unique_ptr<io::SnapshotSeries> snaps_;
  long snap_every_ = 0, ckpt_every_ = 0;
  dem::PreparationSpec spec_;
  dem::PreparationState prep_;
  bool accept_invalid_ = false;
  std::function<void(io::H5File&)> extra_;
  std::function<void()> before_;
};

// j["valid"], j["invalid_reasons"] of run's sample, and j["build"].
void describe_validity(nlohmann::json& j, const SceneRun& run);

// Mean grain diameter, m.
double mean_diameter(const dem::Grains& g);

} // namespace mesogran::app
