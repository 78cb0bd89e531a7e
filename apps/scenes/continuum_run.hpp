// What the continuum scenes (slope, multiscale) share, as SceneRun is for the DEM scenes: the
// run folder (on rank 0) with parameters.prm and status, the time series (cut back to the
// checkpoint on --resume), the field records (.pvd, kept across a resume), the checkpoint
// folder and its progress record (the load stepper's state and the scene's own values, each by
// name), and SIGINT/SIGTERM as a collective "checkpoint and stop". Every call is collective
// unless it says otherwise.
#pragma once

#include <deal.II/base/parameter_handler.h>

#include <mpi.h>

#include <nlohmann/json.hpp>

#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "apps/parameters.hpp"
#include "apps/run_directory.hpp"
#include "apps/scenes/scene_run.hpp"
#include "dem/io/output.hpp"
#include "fem/geometry.hpp"
#include "fem/load_stepping.hpp"
#include "fem/solid.hpp"

namespace mesogran::app {

// The exit code of a continuum run that stopped where Newton failed below the minimum step,
// before its end (README, "Exit codes").
inline constexpr int kExitStoppedAtLimit = 9;

class ContinuumRun {
public:
  // Checks the folder (throws InputError), installs the SIGINT/SIGTERM flag and, on --resume,
  // reads the progress record; writes nothing yet. columns: the time series' header.
  ContinuumRun(const SceneParameters& prm, const RunOptions& opt, MPI_Comm comm,
               std::vector<std::string> columns);
  ~ContinuumRun();

  bool resumed() const { return resumed_; }
  bool root() const { return root_; }
  const std::string& dir() const { return dir_; }
  std::string file(const std::string& name) const { return dir_ + "/" + name; }
  // Checkpoint piece `stem`_r.`ext` of rank r (written by the scene's own save functions).
  std::string piece(const std::string& stem, unsigned r, const std::string& ext) const;
  // The pieces of ranks ranks, and those of the run that wrote the checkpoint being resumed.
  std::vector<std::string> pieces(const std::string& stem, const std::string& ext,
                                  unsigned ranks) const;
  std::vector<std::string> saved_pieces(const std::string& stem, const std::string& ext) const {
    return pieces(stem, ext, saved_ranks_);
  }
  // A resumed run's load-stepper state and scene values (those given to checkpoint()).
  const fem::LoadStepState& saved_state() const { return saved_state_; }
  const nlohmann::json& saved_scene() const { return saved_scene_; }

  // Takes the folder: status "running", parameters.prm, fields/ and checkpoint/, and the time
  // series (rows after the checkpoint's step dropped).
  void open(long steps);
  // Appends a row on rank 0; a failed write stops every rank with an IoError.
  void row(const io::Row& values);
  // Records field file `file` (relative to the folder) at load `at` in the .pvd record `pvd`,
  // rewritten whole (rank 0 only does the writing; call it on every rank).
  void add_field(const std::string& pvd, double at, const std::string& file);
  // After every rank saved its pieces: the progress record, written atomically by rank 0 once
  // the pieces are all on disk.
  void checkpoint(const fem::LoadStepState& state, const nlohmann::json& scene);
  // True on every rank once any rank received SIGINT or SIGTERM.
  bool stop_requested() const;
  // Final status line (rank 0), the time series closed first.
  void finish(const std::string& status);

private:
  MPI_Comm comm_;
  bool root_, resumed_;
  RunOptions opt_;
  const SceneParameters& prm_;
  std::string dir_;
  std::vector<std::string> columns_;
  unsigned saved_ranks_ = 0;
  fem::LoadStepState saved_state_;
  nlohmann::json saved_scene_;
  std::map<std::string, std::vector<std::pair<double, std::string>>> pvd_;
  std::unique_ptr<RunDirectory> run_;
  std::unique_ptr<io::TimeSeries> csv_;
};

// The sections both continuum scenes have, each declared and read side by side (step-44
// style): one name, one unit and one meaning per entry; the scene gives its defaults.

// Loading section, its load steps: Start, Step, Min step, Max step (0: Step), End, Growth,
// Easy iterations (the Type and its own entries are the scene's). Call inside the section.
struct LoadStepDefaults {
  const char *start, *step, *min_step, *max_step, *end, *easy_iterations;
};
void declare_load_steps(dealii::ParameterHandler& ph, const LoadStepDefaults& d);
// Checked with the key named; the displacement control and the ramp are the scene's.
fem::LoadStepSettings read_load_steps(const SceneParameters& prm);

// Loading section, the path following's stops and step (both continuum scenes): Displacement
// step, Min displacement step, Max displacement, Peak drop, Past peak; each scene declares its
// own Control. Call inside the section; read_path_control fills them into s when the scene's
// Control asks for path following (checked with the key named).
void declare_path_control(dealii::ParameterHandler& ph, const char* step_help);
void read_path_control(const SceneParameters& prm, fem::LoadStepSettings& s);
// A step past the limit point under Past peak control = displacement (stepper.by_control_point):
// the control point p advances by the stepper's displacement step along its motion since the
// peak, or against it when the last step brought it back (elastic unloading); so the band
// slides on whichever way the mechanism moves the point (collective).
fem::DisplacementControl advance_control_point(const fem::QuasiStaticSolid& solid,
                                               const dealii::Point<2>& p,
                                               const fem::LoadStepper& stepper);

// Geometry section, a slope's shape: Angle, Crest width, Toe width, Foundation depth, Cells
// per height (Type, Height and the rest are the scene's). Call inside the section.
struct SlopeShapeDefaults {
  const char *angle, *crest_width, *cells_per_height;
};
void declare_slope_shape(dealii::ParameterHandler& ph, const SlopeShapeDefaults& d);
// Geometry/Height and the slope's shape, checked with the key named.
fem::SlopeGeometry read_slope_shape(const SceneParameters& prm);

// Solver section: Tolerance, Correction tolerance, Max iterations, Line search, Linear solver.
struct SolverDefaults {
  const char *tolerance, *max_iterations, *line_search;
};
void declare_solver(dealii::ParameterHandler& ph, const SolverDefaults& d);
fem::NewtonSettings read_newton(const SceneParameters& prm);
// Throws prm.invalid for Solver/Stabilisation in a scene (its solids are QuasiStaticSolid; the
// stabilisation is the second-gradient slope study's).
void refuse_stabilisation(const SceneParameters& prm, const fem::NewtonSettings& newton);

// The load stepper's state as a JSON object, field by field, and back (missing fields keep the
// defaults of LoadStepState).
nlohmann::json to_json(const fem::LoadStepState& s);
fem::LoadStepState load_step_state(const nlohmann::json& j);

} // namespace mesogran::app
