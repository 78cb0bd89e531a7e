#include "apps/scenes/continuum_run.hpp"

#include <deal.II/base/data_out_base.h>
#include <deal.II/base/mpi.h>

#include <cmath>
#include <exception>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "base/error.hpp"

namespace mesogran::app {

void declare_load_steps(dealii::ParameterHandler& ph, const LoadStepDefaults& d) {
  using dealii::Patterns::Double;
  using dealii::Patterns::Integer;
  ph.declare_entry("Start", d.start, Double(),
                   "First load level, reached in one step from the unloaded state [load unit]");
  ph.declare_entry("Step", d.step, Double(0), "First load increment after Start [load unit]");
  ph.declare_entry("Min step", d.min_step, Double(0),
                   "The run ends (limit reached) when a failed step would be cut below this "
                   "[load unit]");
  ph.declare_entry("Max step", d.max_step, Double(0),
                   "Largest load increment; 0: Step [load unit]");
  ph.declare_entry("End", d.end, Double(), "Last load level [load unit]");
  ph.declare_entry("Growth", "1.5", Double(1),
                   "Step growth after a step that converged in at most Easy iterations without "
                   "line search, up to Max step (or Displacement step) [-]");
  ph.declare_entry("Easy iterations", d.easy_iterations, Integer(1), "See Growth [-]");
}

void declare_slope_shape(dealii::ParameterHandler& ph, const SlopeShapeDefaults& d) {
  using dealii::Patterns::Double;
  using dealii::Patterns::Integer;
  ph.declare_entry("Angle", d.angle, Double(0, 90),
                   "slope: angle of the face to the horizontal, below 90 [deg] (26.57: a 2:1 "
                   "slope)");
  ph.declare_entry("Crest width", d.crest_width, Double(0),
                   "slope: flat ground behind the crest [m]");
  ph.declare_entry("Toe width", "0", Double(0),
                   "slope: flat ground in front of the toe [m]; needs a foundation");
  ph.declare_entry("Foundation depth", "0", Double(0),
                   "slope: soil below the toe level [m]; 0: the slope stands on a rigid base");
  ph.declare_entry("Cells per height", d.cells_per_height, Integer(1, 1000),
                   "slope: elements over the slope height (the mesh size is Height / this) [-]");
}

fem::SlopeGeometry read_slope_shape(const SceneParameters& prm) {
  fem::SlopeGeometry geo;
  if (prm.get_double("Geometry/Angle") >= 90)
    throw prm.invalid("Geometry/Angle", "must lie below 90 degrees");
  geo.height = prm.positive("Geometry/Height");
  geo.angle_deg = prm.positive("Geometry/Angle");
  geo.crest_width = prm.get_double("Geometry/Crest width");
  geo.toe_width = prm.get_double("Geometry/Toe width");
  geo.foundation_depth = prm.get_double("Geometry/Foundation depth");
  geo.cells_per_height = static_cast<unsigned>(prm.get_integer("Geometry/Cells per height"));
  if (geo.toe_width > 0 && geo.foundation_depth == 0)
    throw prm.invalid("Geometry/Toe width",
                      "a toe width needs a foundation (Foundation depth > 0)");
  return geo;
}

void declare_solver(dealii::ParameterHandler& ph, const SolverDefaults& d) {
  using dealii::Patterns::Bool;
  using dealii::Patterns::Double;
  using dealii::Patterns::Integer;
  using dealii::Patterns::Selection;
  ph.enter_subsection("Solver");
  ph.declare_entry("Tolerance", d.tolerance, Double(0),
                   "Newton: |residual| / |forces| (an REV stress is noisy below ~1e-6) [-]");
  ph.declare_entry("Correction tolerance", "0", Double(0),
                   "Newton also stops when |correction| / |step displacement| is below this "
                   "(0: off; Guo & Zhao use 1e-2) [-]");
  ph.declare_entry("Max iterations", d.max_iterations, Integer(1),
                   "Newton iterations per step [-]");
  ph.declare_entry("Line search", d.line_search, Bool(),
                   "Backtracking on the residual norm (with REVs each trial runs every REV)");
  ph.declare_entry("Anderson depth", "0", Integer(0, 20),
                   "Anderson acceleration of Newton over this many previous iterations (0: "
                   "off), for the REVs' contact tangent, stiffer than the REVs: near a peak its "
                   "plain iterations contract by ~0.95 each; not with displacement control [-]");
  ph.declare_entry("Noise floor factor", "0", Double(0),
                   "A step is also converged when its residual is at most this many times the "
                   "noise of the point laws' response, measured at Newton's 5th iteration by "
                   "three probe changes of the step (0: off; for REVs, whose stress is a rough "
                   "function of the strain; a yield kink reads as noise too) [-]");
  ph.declare_entry("Noise probe", "0.25", Double(1e-12, 0.5),
                   "Size of the probe changes of the step that measure the noise, a fraction "
                   "of the step; the REVs' roughness grows with it, so match Newton's "
                   "corrections near a stall (5-50 % of the step) [-]");
  ph.declare_entry("Stabilisation", "0", Double(0),
                   "A body force -density x this x the step's displacement resisting each "
                   "step's motion, for Newton past a peak with REVs; its share of the body "
                   "load's work is reported per step (0: off; the second-gradient solid of "
                   "the slope study, mesogran localisation --geometry slope, only) [1/s^2]");
  ph.declare_entry("Linear solver", "mumps", Selection("mumps|gmres-amg"),
                   "mumps: direct (robust near the limit load); gmres-amg: iterative, for "
                   "large meshes");
  ph.leave_subsection();
}

fem::LoadStepSettings read_load_steps(const SceneParameters& prm) {
  fem::LoadStepSettings s;
  s.start = prm.get_double("Loading/Start");
  s.end = prm.get_double("Loading/End");
  s.step = prm.positive("Loading/Step");
  s.min_step = prm.positive("Loading/Min step");
  s.max_step = prm.positive("Loading/Max step", true);
  if (s.max_step == 0) s.max_step = s.step;
  s.growth = prm.get_double("Loading/Growth");
  s.easy_iterations = static_cast<unsigned>(prm.get_integer("Loading/Easy iterations"));
  if (!(s.end > s.start)) throw prm.invalid("Loading/End", "must exceed Start");
  if (s.min_step > s.step) throw prm.invalid("Loading/Min step", "must not exceed Step");
  if (s.max_step < s.step) throw prm.invalid("Loading/Max step", "must not be below Step");
  return s;
}

void declare_path_control(dealii::ParameterHandler& ph, const char* step_help) {
  using dealii::Patterns::Double;
  ph.declare_entry("Displacement step", "1e-3", Double(0), step_help);
  ph.declare_entry("Min displacement step", "1.25e-4", Double(0),
                   "path following: a step cut below this ends the run [m]");
  ph.declare_entry("Max displacement", "0.1", Double(0),
                   "path following: the run ends when the control point has moved this far [m]");
  ph.declare_entry("Peak drop", "0.1", Double(0, 1),
                   "path following: the run ends once the load has fallen this fraction below "
                   "its peak [-]");
  ph.declare_entry("Past peak", "0", Double(0),
                   "path following: > 0, the run ends once, past the peak (the load below it), "
                   "the control point has moved this many times its displacement at the peak "
                   "(2: to twice the peak displacement); 0: no such stop [-]");
  ph.declare_entry("Past peak control", "arc-length",
                   dealii::Patterns::Selection("arc-length|displacement"),
                   "arc-length control of a slope: arc-length (every step) or displacement "
                   "(once the load has fallen 0.1 % below its peak, each step moves the control "
                   "point on by Displacement step along its motion since the peak, and the load "
                   "is the unknown: past a limit point the path cannot turn into elastic "
                   "unloading, where the control point moves back; a snap-back of the control "
                   "point cannot be followed either)");
}

void read_path_control(const SceneParameters& prm, fem::LoadStepSettings& s) {
  s.displacement_step = prm.positive("Loading/Displacement step");
  s.min_displacement_step = prm.positive("Loading/Min displacement step");
  if (s.displacement_control && s.min_displacement_step > s.displacement_step)
    throw prm.invalid("Loading/Min displacement step", "must not exceed Displacement step");
  s.max_displacement = prm.positive("Loading/Max displacement");
  s.peak_drop = prm.get_double("Loading/Peak drop");
  s.past_peak = prm.get_double("Loading/Past peak");
  s.control_point_past_limit = prm.get("Loading/Past peak control") == "displacement";
}

fem::DisplacementControl advance_control_point(const fem::QuasiStaticSolid& solid,
                                               const dealii::Point<2>& p,
                                               const fem::LoadStepper& stepper) {
  fem::DisplacementControl c;
  c.point = p;
  const fem::LoadStepState& st = stepper.state();
  c.direction = solid.displacement_near(p);
  c.direction[0] -= st.peak_ux, c.direction[1] -= st.peak_uy;
  if (st.moved_back) c.direction *= -1.0;
  if (!(c.direction.norm() > 0)) throw std::runtime_error("the control point did not move");
  c.increment = stepper.displacement_step();
  c.from_last_step = true, c.last_load_increment = stepper.last_increment();
  return c;
}

fem::NewtonSettings read_newton(const SceneParameters& prm) {
  fem::NewtonSettings n;
  n.tolerance = prm.positive("Solver/Tolerance");
  n.correction_tolerance = prm.get_double("Solver/Correction tolerance");
  n.max_iterations = static_cast<unsigned>(prm.get_integer("Solver/Max iterations"));
  n.line_search = prm.get_bool("Solver/Line search");
  n.anderson_depth = static_cast<unsigned>(prm.get_integer("Solver/Anderson depth"));
  n.noise_factor = prm.get_double("Solver/Noise floor factor");
  n.noise_probe = prm.get_double("Solver/Noise probe");
  n.linear_solver = prm.get("Solver/Linear solver");
  n.stabilisation = prm.get_double("Solver/Stabilisation");
  return n;
}

void refuse_stabilisation(const SceneParameters& prm, const fem::NewtonSettings& newton) {
  if (newton.stabilisation > 0)
    throw prm.invalid("Solver/Stabilisation",
                      "acts in the second-gradient solid of mesogran localisation only");
}

nlohmann::json to_json(const fem::LoadStepState& s) {
  nlohmann::json j = nlohmann::json::object();
  fem::LoadStepState::each(s, [&](const char* name, const auto& v) { j[name] = v; });
  return j;
}

fem::LoadStepState load_step_state(const nlohmann::json& j) {
  fem::LoadStepState s;
  fem::LoadStepState::each(s, [&](const char* name, auto& v) { v = j.value(name, v); });
  return s;
}

namespace {

// A progress record of the first multiscale checkpoints (before the load stepper had its own
// state): steps, level (converged), step, ramp (committed), displacement_step, peak.
fem::LoadStepState legacy_state(const nlohmann::json& j) {
  fem::LoadStepState s;
  s.steps = j.at("steps").get<long>();
  s.converged = j.at("level").get<double>();
  s.level = s.converged;
  s.step = j.at("step").get<double>();
  s.committed_ramp = j.value("ramp", 1.0);
  s.displacement_step = j.value("displacement_step", 0.0);
  if (j.contains("peak") && j["peak"].is_number()) {
    s.peak = j["peak"].get<double>();
    s.peak_displacement = j.value("peak_displacement", 0.0);
    s.has_peak = true;
  }
  return s;
}

} // namespace

ContinuumRun::ContinuumRun(const SceneParameters& prm, const RunOptions& opt, MPI_Comm comm,
                           std::vector<std::string> columns)
    : comm_(comm), root_(dealii::Utilities::MPI::this_mpi_process(comm) == 0),
      resumed_(!opt.resume_dir.empty()), opt_(opt), prm_(prm), dir_(opt.dir()),
      columns_(std::move(columns)) {
  // Checked before minutes of work (every rank sees the same files).
  RunDirectory::require(dir_, opt_.folder_use());
  // From here on SIGINT / SIGTERM only ask the load loop to stop: a signal during the set-up
  // (REV preparation, mesh, solver) must not kill the process half-way.
  install_stop_handlers();
  if (!resumed_) return;
  const std::string path = dir_ + "/checkpoint/progress.json";
  std::ifstream in(path);
  if (!in) throw InputError("no checkpoint to resume from", path, 0, "--resume");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
    saved_ranks_ = j.at("ranks").get<unsigned>();
    if (j.contains("load_stepper")) {
      saved_state_ = load_step_state(j.at("load_stepper"));
      saved_scene_ = j.value("scene", nlohmann::json::object());
      const nlohmann::json fields = j.value("fields", nlohmann::json::object());
      for (const auto& [name, list] : fields.items())
        for (const auto& e : list)
          pvd_[name].emplace_back(e.at(0).get<double>(), e.at(1).get<std::string>());
    } else {
      saved_state_ = legacy_state(j);
    }
  } catch (const std::exception& e) {
    throw InputError(std::string("the checkpoint cannot be read: ") + e.what(), path, 0,
                     "--resume");
  }
}

ContinuumRun::~ContinuumRun() = default;

std::string ContinuumRun::piece(const std::string& stem, unsigned r, const std::string& ext) const {
  return dir_ + "/checkpoint/" + stem + "_" + std::to_string(r) + "." + ext;
}

std::vector<std::string> ContinuumRun::pieces(const std::string& stem, const std::string& ext,
                                              unsigned ranks) const {
  std::vector<std::string> files;
  for (unsigned r = 0; r < ranks; ++r)
    files.push_back(piece(stem, r, ext));
  return files;
}

void ContinuumRun::open(long steps) {
  if (root_) {
    run_ = std::make_unique<RunDirectory>(dir_, opt_.folder_use());
    io::write_atomically(run_->file("parameters.prm"), parameters_text(prm_, opt_, steps));
    std::filesystem::create_directories(dir_ + "/fields");
    std::filesystem::create_directories(dir_ + "/checkpoint");
    const std::string ts = run_->file("timeseries.csv");
    // Rows written after the checkpoint are computed again.
    if (resumed_ && std::filesystem::exists(ts))
      io::keep_csv_rows(ts, [steps](long, const std::string& line) {
        return std::stol(line.substr(0, line.find(','))) <= steps;
      });
    csv_ = std::make_unique<io::TimeSeries>(ts, columns_, resumed_);
  }
  MPI_Barrier(comm_); // the folder exists before any rank writes into it
}

void ContinuumRun::row(const io::Row& values) {
  std::exception_ptr failed;
  if (csv_) try {
      csv_->row(values);
    } catch (const IoError&) {
      failed = std::current_exception();
    }
  if (dealii::Utilities::MPI::max(failed ? 1 : 0, comm_)) {
    if (failed) std::rethrow_exception(failed);
    throw IoError("rank 0 could not append a row", "timeseries.csv");
  }
}

void ContinuumRun::add_field(const std::string& pvd, double at, const std::string& file) {
  auto& list = pvd_[pvd];
  list.emplace_back(at, file);
  if (!root_) return;
  std::ostringstream o; // rewritten whole each time: atomically, never half written
  dealii::DataOutBase::write_pvd_record(o, list);
  io::write_atomically(dir_ + "/" + pvd, o.str());
}

void ContinuumRun::checkpoint(const fem::LoadStepState& state, const nlohmann::json& scene) {
  MPI_Barrier(comm_); // every piece is on disk before the progress record names it
  if (!root_) return;
  nlohmann::json j;
  j["ranks"] = dealii::Utilities::MPI::n_mpi_processes(comm_);
  j["load_stepper"] = to_json(state);
  j["scene"] = scene;
  nlohmann::json fields = nlohmann::json::object();
  for (const auto& [name, list] : pvd_) {
    nlohmann::json l = nlohmann::json::array();
    for (const auto& [at, file] : list)
      l.push_back({at, file});
    fields[name] = l;
  }
  j["fields"] = fields;
  io::write_atomically(dir_ + "/checkpoint/progress.json", j.dump(2) + "\n");
}

bool ContinuumRun::stop_requested() const {
  return dealii::Utilities::MPI::max(app::stop_requested() ? 1 : 0, comm_) > 0;
}

void ContinuumRun::finish(const std::string& status) {
  csv_.reset();
  if (run_) run_->finish(status);
}

} // namespace mesogran::app
