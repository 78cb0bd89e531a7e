#include "apps/scenes/scene_run.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "apps/build_info.hpp"
#include "base/error.hpp"

namespace mesogran::app {

using dealii::Patterns::Double;
using dealii::Patterns::Integer;

void declare_preparation(dealii::ParameterHandler& ph, bool deposition, const char* damping,
                         const char* unbalanced, const char* max_steps) {
  ph.enter_subsection("Preparation");
  ph.declare_entry("Initial friction angle", "35", Double(0, 89),
                   deposition ? "Grain friction during the gravity deposition [deg]"
                              : "Grain friction during the radius growth [deg]");
  ph.declare_entry("Final friction angle", "0", Double(0, 89),
                   "Friction is then lowered linearly in angle to this value (dense: 0; equal to "
                   "the initial angle: no reduction, loose) [deg]");
  ph.declare_entry("Friction reduction steps", "20000", Integer(1),
                   "Steps of the friction reduction [-]");
  ph.declare_entry("Friction stage", "0", Double(0, 89),
                   "> 0: lower the friction angle by this much at a time, each drop followed by "
                   "equilibrium before the porosity is compared with the target (for heavily "
                   "damped packings, which compact slower than a continuous reduction); 0: "
                   "continuous over the reduction steps [deg]");
  ph.declare_entry("Target porosity", "0", Double(0, 0.99),
                   deposition ? "Stop the reduction once the phi_80 porosity (5.4) is at or below "
                                "this; 0: reduce to the final angle [-]"
                              : "Stop the reduction once the box porosity is at or below this; 0: "
                                "reduce to the final angle [-]");
  ph.declare_entry("Unbalanced force tolerance", unbalanced, Double(0),
                   "Equilibrium when the unbalanced force (Eq. 2.30) is below this [-]");
  ph.declare_entry("Local damping", damping, Double(0, 0.99),
                   "Cundall damping during the preparation (thesis: 0.05) [-]");
  ph.declare_entry("Reduction damping", "-1", Double(-1, 0.99),
                   "Cundall damping from the friction reduction on (a loose deposit settles "
                   "under heavy damping, and equilibrates faster under a light one); -1: the "
                   "local damping above [-]");
  ph.declare_entry("Maximum steps", max_steps, Integer(1),
                   "Budget of the preparation; a sample that has not reached its targets by then "
                   "fails the run (exit 6) [-]");
  ph.declare_entry("Accept invalid sample", "false", dealii::Patterns::Bool(),
                   "Go on with a sample that missed its targets (budget, pressure, coordination "
                   "above 2); summary.json then says \"valid\": false with the reasons [-]");
  if (!deposition) {
    ph.declare_entry("Confining pressure", "1e5", Double(0),
                     "sigma_0: radius growth target, then servo stress of every wall [Pa]");
    ph.declare_entry("Pressure tolerance", "0.01", Double(0),
                     "Wall stresses within this fraction of sigma_0 [-]");
    ph.declare_entry("Growth rate", "2e-5", Double(0),
                     "Largest relative radius growth per step; slower growth gives looser samples "
                     "(2e-5: S2 loose 0.210, 2e-3: 0.194 at 400 grains) [-]");
    ph.declare_entry("Expected porosity", "0.2", Double(0.01, 0.9),
                     "The cloud starts smaller by the factor that brings the radii to the given "
                     "mean radius at this porosity [-]");
    ph.declare_entry("Wall max speed", "0.2", Double(0), "Speed cap of the servo walls [m/s]");
    ph.declare_entry("Servo gain", "0.3", Double(0),
                     "Fraction of the wall force gap closed per step, over the wall stiffness [-]");
  }
  ph.leave_subsection();
}

dem::PreparationSpec preparation_spec(const SceneParameters& prm, bool deposition, double density,
                                      dem::MassModel model) {
  const double deg = M_PI / 180;
  dem::PreparationSpec s;
  s.gravity_deposition = deposition;
  s.initial_friction = std::tan(prm.get_double("Preparation/Initial friction angle") * deg);
  s.final_friction = std::tan(prm.get_double("Preparation/Final friction angle") * deg);
  if (s.final_friction > s.initial_friction)
    throw prm.invalid("Preparation/Final friction angle", "must not exceed the initial angle");
  s.reduction_steps = prm.get_integer("Preparation/Friction reduction steps");
  s.friction_stage = prm.get_double("Preparation/Friction stage") * deg;
  s.reduction_damping = prm.get_double("Preparation/Reduction damping");
  s.target_porosity = prm.get_double("Preparation/Target porosity");
  s.unbalanced_tolerance = prm.positive("Preparation/Unbalanced force tolerance");
  s.max_steps = prm.get_integer("Preparation/Maximum steps");
  s.density = density;
  s.mass_model = model;
  if (!deposition) {
    s.pressure = prm.positive("Preparation/Confining pressure");
    s.pressure_tolerance = prm.positive("Preparation/Pressure tolerance");
    s.growth_rate = prm.positive("Preparation/Growth rate");
  }
  return s;
}

double mean_diameter(const dem::Grains& g) {
  double d = 0;
  for (double r : g.r)
    d += 2 * r;
  return g.size() ? d / static_cast<double>(g.size()) : 0.0;
}

std::string build_line() {
  return std::string("mesogran ") + build::kVersion + ", commit " + build::kCommit + ", " +
         build::kCompiler + ", " + build::kBuildType + ", flags '" + build::kFloatFlags + "'";
}

void describe_build(nlohmann::json& j) {
  j["build"] = {{"version", build::kVersion},
                {"commit", build::kCommit},
                {"compiler", build::kCompiler},
                {"build_type", build::kBuildType},
                {"float_flags", build::kFloatFlags}};
}

void describe_validity(nlohmann::json& j, const SceneRun& run) {
  const std::string why = run.invalid_reason();
  j["valid"] = why.empty();
  j["invalid_reasons"] = why.empty() ? nlohmann::json::array() : nlohmann::json::array({why});
  describe_build(j);
}

std::string parameters_text(const SceneParameters& prm, const RunOptions& opt, long step) {
  std::string history = "# written by " + build_line() + "\n";
  if (!opt.resume_dir.empty()) {
    std::ifstream old((std::filesystem::path(opt.resume_dir) / "parameters.prm").string());
    std::string line;
    while (std::getline(old, line) && line.rfind("#", 0) == 0)
      if (line.rfind("# resumed", 0) == 0) history += line + "\n";
    history += "# resumed at step " + std::to_string(step) +
               (opt.resume_changes.empty() ? std::string(", nothing changed") : ":");
    for (const auto& c : opt.resume_changes)
      history += " [" + c + "]";
    history += "\n";
  }
  return history + prm.to_prm();
}

bool may_change_on_resume(const std::string& path) {
  // The end of the loading, the outputs, and how a continuum step seeks its equilibrium and
  // follows its path (the Newton settings, the REV tangent, load, displacement or arc-length
  // control: a method, not the physics; the change is recorded in parameters.prm), so that a
  // run stalled near a peak can go on with another method.
  static const char* allowed[] = {"Loading/Final axial strain",
                                  "Loading/Critical state from",
                                  "Tilt/Final angle",
                                  "Loading/End",
                                  "Loading/Max displacement",
                                  "Driving/Tangent",
                                  "Driving/Perturbation",
                                  "Driving/Retry with perturbation",
                                  "Loading/Control",
                                  "Loading/Displacement step",
                                  "Loading/Min displacement step"};
  if (path.rfind("Output/", 0) == 0 || path.rfind("Solver/", 0) == 0) return true;
  for (const char* a : allowed)
    if (path == a) return true;
  return false;
}

namespace {
// What a prepared sample must share with the scene that loads it.
void check_sample(const dem::Simulation& loaded, const dem::Simulation& scene,
                  const SceneParameters& prm, const std::string& file) {
  const bool from_cloud = prm.get("Sample/Grain file").empty();
  if (from_cloud && loaded.grains.size() != scene.grains.size())
    throw InputError("the sample has " + std::to_string(loaded.grains.size()) +
                         " grains, the scene " + std::to_string(scene.grains.size()) +
                         ": set Sample/Number of grains to the sample's count or prepare a new one",
                     file, 0, "--sample");
  auto differs = [](double a, double b) { return std::fabs(a - b) > 1e-9 * std::fabs(b); };
  const auto& a = loaded.law;
  const auto& b = scene.law;
  std::string what;
  if (differs(a.normal.young, b.normal.young))
    what = "Contact/Young modulus " + std::to_string(a.normal.young);
  else if (differs(a.tangential.stiffness_ratio, b.tangential.stiffness_ratio))
    what = "Contact/Stiffness ratio " + std::to_string(a.tangential.stiffness_ratio);
  else if (differs(loaded.thickness, scene.thickness))
    what = "Sample/Thickness " + std::to_string(loaded.thickness);
  else if (!loaded.grains.m.empty() && !scene.grains.m.empty()) {
    const double rho_a = loaded.grains.m[0] / std::pow(loaded.grains.r[0], 3);
    const double rho_b = scene.grains.m[0] / std::pow(scene.grains.r[0], 3);
    if (std::fabs(rho_a - rho_b) > 1e-6 * rho_b) what = "Sample/Density (or Mass model)";
  }
  if (!what.empty())
    throw InputError("the sample was prepared with another material (" + what +
                         "): set the scene to the sample's values or prepare a new sample",
                     file, 0, "--sample");
}
} // namespace

SceneRun::SceneRun(const SceneParameters& prm, const RunOptions& opt, dem::Simulation& sim,
                   io::SceneState& scene, const std::vector<std::string>& columns,
                   const std::string& sample_kind)
    : prm_(prm), opt_(opt), sim_(sim), scene_(scene), columns_(columns) {
  resumed_ = !opt.resume_dir.empty();
  accept_invalid_ = prm.get_bool("Preparation/Accept invalid sample");
  snap_every_ = prm.get_integer("Output/Snapshot interval");
  ckpt_every_ = prm.get_integer("Output/Checkpoint interval");
  RunDirectory::require(opt.dir(), opt.folder_use());
  scene_.emplace("snapshots", 0);
  if (resumed_) {
    const std::string ckpt = (std::filesystem::path(opt.resume_dir) / "checkpoint.h5").string();
    if (!std::filesystem::exists(ckpt))
      throw InputError("no checkpoint to resume from (the run stopped before its first one)", ckpt,
                       0, "--resume");
    try {
      io::load_checkpoint(ckpt, sim_, scene_);
    } catch (const std::exception& e) {
      throw InputError(std::string("the checkpoint cannot be read: ") + e.what(), ckpt, 0,
                       "--resume");
    }
    if (opt.threads > 0) sim_.threads = opt.threads; // exact continuation needs the same count
    if (scene_.count("prep_phase")) {
      prep_.phase = static_cast<dem::PrepPhase>(static_cast<int>(scene_["prep_phase"]));
      prep_.steps = static_cast<long>(scene_["prep_steps"]);
      prep_.phase_steps = static_cast<long>(scene_["prep_phase_steps"]);
      prep_.grown = scene_["prep_grown"];
      prep_.friction_end = scene_["prep_friction_end"];
      if (scene_.count("prep_settling")) { // written since the staged reduction
        prep_.settling = scene_["prep_settling"] > 0;
        prep_.stages = static_cast<int>(scene_["prep_stages"]);
      }
    }
    return;
  }
  if (opt.sample_file.empty() || !std::filesystem::exists(opt.sample_file)) return;
  io::SceneState sample;
  auto loaded = std::make_unique<dem::Simulation>();
  try {
    io::load_checkpoint(opt.sample_file, *loaded, sample);
  } catch (const std::exception& e) {
    throw InputError(std::string("cannot read the prepared sample: ") + e.what(), opt.sample_file,
                     0, "--sample");
  }
  const bool periodic =
      sample.count("sample_kind_periodic_x") && sample["sample_kind_periodic_x"] > 0;
  if (periodic != (sample_kind == "periodic-x"))
    throw InputError("the prepared sample is " +
                         std::string(periodic ? "periodic in x" : "a wall box") +
                         ", this scene needs " + sample_kind,
                     opt.sample_file, 0, "--sample");
  check_sample(*loaded, sim_, prm_, opt.sample_file);
  sample_ = std::move(loaded);
}

std::string SceneRun::invalid_reason() const {
  if (!scene_.count("invalid_preparation")) return "";
  std::ifstream in(run_->file("invalid_sample.txt"));
  std::string line;
  std::getline(in, line);
  return line.empty() ? "the preparation missed its targets" : line;
}

void SceneRun::open() {
  run_ = std::make_unique<RunDirectory>(opt_.dir(), opt_.folder_use());
  io::write_atomically(run_->file("parameters.prm"), parameters_text(prm_, opt_, sim_.step));
  if (resumed_) {
    // The rows after the checkpoint's step are written again.
    io::keep_csv_rows(run_->file("timeseries.csv"), [&](long, const std::string& line) {
      return std::stol(line.substr(0, line.find(','))) <= sim_.step;
    });
    std::fprintf(stderr, "resumed %s at step %ld\n", dir().c_str(), sim_.step);
  }
  ts_ = std::make_unique<io::TimeSeries>(run_->file("timeseries.csv"), columns_, resumed_);
  snaps_ = std::make_unique<io::SnapshotSeries>(dir());
  snaps_->resume(static_cast<std::size_t>(scene_["snapshots"]));
}

void SceneRun::snapshot() {
  snaps_->write(sim_);
  scene_["snapshots"] = static_cast<double>(snaps_->count());
}

void SceneRun::save_preparation_state() {
  scene_["prep_phase"] = static_cast<double>(static_cast<int>(prep_.phase));
  scene_["prep_steps"] = static_cast<double>(prep_.steps);
  scene_["prep_phase_steps"] = static_cast<double>(prep_.phase_steps);
  scene_["prep_grown"] = prep_.grown;
  scene_["prep_friction_end"] = prep_.friction_end;
  scene_["prep_settling"] = prep_.settling ? 1.0 : 0.0;
  scene_["prep_stages"] = static_cast<double>(prep_.stages);
}

void SceneRun::checkpoint() {
  if (before_) before_();
  scene_["snapshots"] = static_cast<double>(snaps_->count());
  save_preparation_state();
  io::save_checkpoint(sim_, scene_, run_->file("checkpoint.h5"), extra_);
}

void SceneRun::start_preparation(const dem::PreparationSpec& spec) {
  spec_ = spec;
  if (!resumed_) prep_ = dem::start_preparation(sim_, spec_);
}

bool SceneRun::advance_preparation() {
  if (!dem::advance_preparation(sim_, spec_, prep_)) return false;
  const double porosity = spec_.porosity ? spec_.porosity(sim_) : sim_.porosity();
  std::fprintf(
      stderr,
      "\npreparation ended after %ld steps: %zu grains, porosity %.4f, coordination %.3f, friction "
      "%.2f deg%s, unbalanced force %.2g\n",
      prep_.steps, sim_.grains.size(), porosity, sim_.coordination(),
      std::atan(prep_.friction_end) * 180 / M_PI,
      prep_.stages ? (" after " + std::to_string(prep_.stages) + " stages").c_str() : "",
      sim_.unbalanced_force());
  // A sample that missed its targets is not the experiment the scene describes.
  std::string why;
  for (const std::string& s : dem::preparation_shortfalls(sim_, spec_, prep_))
    why += "; " + s;
  if (!why.empty()) {
    why = "preparation stopped before its targets" + why;
    if (!accept_invalid_) throw PreparationError(why);
    std::fprintf(stderr, "warning: %s (accepted: Preparation/Accept invalid sample)\n",
                 why.c_str());
    scene_["invalid_preparation"] = 1;
    io::write_atomically(run_->file("invalid_sample.txt"), why + "\n");
  }
  save_preparation_state();
  io::SceneState sample{{"sample_kind_periodic_x", sim_.cell.periodic_x ? 1.0 : 0.0},
                        {"preparation_steps", static_cast<double>(prep_.steps)}};
  io::save_checkpoint(sim_, sample, run_->file("sample.h5"));
  // The same sample as text, readable as a Sample/Grain file and by other codes (YADE peer
  // check, docs/peer_check.md); wall positions in the comments.
  std::ostringstream csv;
  csv.precision(17);
  csv << "# prepared sample: " << sim_.grains.size() << " grains, porosity " << sim_.porosity()
      << ", thickness " << sim_.thickness << " m\n";
  for (const auto& w : sim_.walls)
    csv << "# wall " << w.name << " " << w.position << "\n";
  if (sim_.cell.periodic_x) csv << "# periodic x, width " << sim_.cell.width(0) << "\n";
  csv << "x,y,r\n";
  for (std::size_t i = 0; i < sim_.grains.size(); ++i)
    csv << sim_.grains.x[i] << "," << sim_.grains.y[i] << "," << sim_.grains.r[i] << "\n";
  io::write_atomically(run_->file("sample.csv"), csv.str());
  if (!opt_.sample_file.empty() && !std::filesystem::exists(opt_.sample_file))
    io::save_checkpoint(sim_, sample, opt_.sample_file);
  return true;
}

bool SceneRun::load_sample() {
  if (!sample_) return false;
  const dem::Simulation& loaded = *sample_;
  // The grains, walls, cell and contact state come from the file; the time and step restart.
  sim_.grains = loaded.grains;
  sim_.walls = loaded.walls;
  sim_.cell = loaded.cell;
  sim_.pairs = loaded.pairs;
  sim_.thickness = loaded.thickness;
  sim_.law.friction = loaded.law.friction;
  prep_.phase = dem::PrepPhase::kDone;
  prep_.friction_end = loaded.law.friction;
  std::fprintf(stderr, "loaded prepared sample %s: %zu grains, porosity %.4f\n",
               opt_.sample_file.c_str(), sim_.grains.size(), sim_.porosity());
  return true;
}

int SceneRun::loop(const std::function<bool()>& step, const std::function<double()>& fraction,
                   const std::function<std::string()>& phase) {
  install_stop_handlers();
  Progress progress(opt_.progress);
  try {
    while (step()) {
      if (snap_every_ > 0 && sim_.step % snap_every_ == 0) snapshot();
      if (ckpt_every_ > 0 && sim_.step % ckpt_every_ == 0) checkpoint();
      progress.update(fraction(), sim_.step, phase());
      if (stop_requested()) {
        progress.done();
        checkpoint();
        run_->finish("interrupted (checkpoint written at step " + std::to_string(sim_.step) + ")");
        std::fprintf(stderr, "interrupted: checkpoint written; continue with --resume %s\n",
                     dir().c_str());
        return 3;
      }
    }
  } catch (const NumericalError& e) {
    progress.done();
    run_->finish(std::string("failed: numerical blow-up: ") + e.what());
    std::fprintf(stderr, "numerical error: %s\n", e.what());
    return 4;
  } catch (const PreparationError& e) {
    progress.done();
    run_->finish(std::string("failed: ") + e.what());
    std::fprintf(stderr, "error: %s\n", e.what());
    return 6;
  }
  progress.done();
  return 0;
}

void SceneRun::complete(const std::vector<PlotSpec>& plots) {
  snapshot();
  checkpoint();
  if (prm_.get_bool("Output/Plots"))
    draw_plots(dir(), run_->file("timeseries.csv"), columns_, plots);
  run_->finish("completed");
  std::fprintf(stderr, "completed %ld steps; outputs in %s\n", sim_.step, dir().c_str());
}

} // namespace mesogran::app
