#include "apps/scenes/scene_run.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "dem/error.hpp"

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
  ph.declare_entry("Target porosity", "0", Double(0, 0.99),
                   deposition ? "Stop the reduction once the phi_80 porosity (5.4) is at or below "
                                "this; 0: reduce to the final angle [-]"
                              : "Stop the reduction once the box porosity is at or below this; 0: "
                                "reduce to the final angle [-]");
  ph.declare_entry("Unbalanced force tolerance", unbalanced, Double(0),
                   "Equilibrium when the unbalanced force (Eq. 2.30) is below this [-]");
  ph.declare_entry("Local damping", damping, Double(0, 0.99),
                   "Cundall damping during the preparation (thesis: 0.05) [-]");
  ph.declare_entry("Maximum steps", max_steps, Integer(1),
                   "Give up (with a warning) after this many preparation steps [-]");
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

namespace {
// Keeps the header and the rows with step <= last_step (a resumed run rewrites the rest).
void truncate_timeseries(const std::string& path, long last_step) {
  std::ifstream in(path);
  std::string line, out;
  bool header = true;
  while (std::getline(in, line)) {
    if (header || std::stol(line.substr(0, line.find(','))) <= last_step) out += line + "\n";
    header = false;
  }
  in.close();
  io::write_atomically(path, out);
}
} // namespace

SceneRun::SceneRun(const SceneParameters& prm, const RunOptions& opt, dem::Simulation& sim,
                   io::SceneState& scene, const std::vector<std::string>& columns)
    : prm_(prm), opt_(opt), sim_(sim), scene_(scene),
      run_(opt.resume_dir.empty() ? opt.out_dir : opt.resume_dir), columns_(columns) {
  resumed_ = !opt.resume_dir.empty();
  snap_every_ = prm.get_integer("Output/Snapshot interval");
  ckpt_every_ = prm.get_integer("Output/Checkpoint interval");
  io::write_atomically(run_.file("parameters.prm"), prm.to_prm());
  scene_.emplace("snapshots", 0);
  if (resumed_) {
    io::load_checkpoint(run_.file("checkpoint.h5"), sim_, scene_);
    if (opt.threads > 0) sim_.threads = opt.threads; // exact continuation needs the same count
    truncate_timeseries(run_.file("timeseries.csv"), sim_.step);
    std::fprintf(stderr, "resumed %s at step %ld\n", dir().c_str(), sim_.step);
    if (scene_.count("prep_phase")) {
      prep_.phase = static_cast<dem::PrepPhase>(static_cast<int>(scene_["prep_phase"]));
      prep_.steps = static_cast<long>(scene_["prep_steps"]);
      prep_.phase_steps = static_cast<long>(scene_["prep_phase_steps"]);
      prep_.grown = scene_["prep_grown"];
      prep_.friction_end = scene_["prep_friction_end"];
    }
  }
  ts_ = std::make_unique<io::TimeSeries>(run_.file("timeseries.csv"), columns_, resumed_);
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
}

void SceneRun::checkpoint() {
  scene_["snapshots"] = static_cast<double>(snaps_->count());
  save_preparation_state();
  io::save_checkpoint(sim_, scene_, run_.file("checkpoint.h5"));
}

void SceneRun::start_preparation(const dem::PreparationSpec& spec) {
  spec_ = spec;
  if (!resumed_) prep_ = dem::start_preparation(sim_, spec_);
}

bool SceneRun::advance_preparation() {
  if (!dem::advance_preparation(sim_, spec_, prep_)) return false;
  if (!prep_.converged)
    std::fprintf(stderr, "\nwarning: preparation stopped after %ld steps without equilibrium\n",
                 prep_.steps);
  std::fprintf(stderr,
               "\nprepared in %ld steps: %zu grains, porosity %.4f, coordination %.3f, friction "
               "%.1f deg, unbalanced force %.2g\n",
               prep_.steps, sim_.grains.size(),
               spec_.porosity ? spec_.porosity(sim_) : sim_.porosity(), sim_.coordination(),
               std::atan(prep_.friction_end) * 180 / M_PI, sim_.unbalanced_force());
  save_preparation_state();
  io::SceneState sample{{"sample_kind_periodic_x", sim_.cell.periodic_x ? 1.0 : 0.0},
                        {"preparation_steps", static_cast<double>(prep_.steps)}};
  io::save_checkpoint(sim_, sample, run_.file("sample.h5"));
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
  io::write_atomically(run_.file("sample.csv"), csv.str());
  if (!opt_.sample_file.empty() && !std::filesystem::exists(opt_.sample_file))
    io::save_checkpoint(sim_, sample, opt_.sample_file);
  return true;
}

bool SceneRun::load_sample(const std::string& kind) {
  if (opt_.sample_file.empty() || !std::filesystem::exists(opt_.sample_file)) return false;
  io::SceneState sample;
  dem::Simulation loaded;
  try {
    io::load_checkpoint(opt_.sample_file, loaded, sample);
  } catch (const std::exception& e) {
    throw InputError(std::string("cannot read the prepared sample: ") + e.what(), opt_.sample_file);
  }
  const bool periodic =
      sample.count("sample_kind_periodic_x") && sample["sample_kind_periodic_x"] > 0;
  if (periodic != (kind == "periodic-x"))
    throw InputError("the prepared sample is " +
                         std::string(periodic ? "periodic in x" : "a wall box") +
                         ", this scene needs " + kind,
                     opt_.sample_file);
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
        run_.finish("interrupted (checkpoint written at step " + std::to_string(sim_.step) + ")");
        std::fprintf(stderr, "interrupted: checkpoint written; continue with --resume %s\n",
                     dir().c_str());
        return 3;
      }
    }
  } catch (const NumericalError& e) {
    progress.done();
    run_.finish(std::string("failed: ") + e.what());
    std::fprintf(stderr, "error: %s\n", e.what());
    return 4;
  }
  progress.done();
  return 0;
}

void SceneRun::complete(const std::vector<PlotSpec>& plots) {
  snapshot();
  checkpoint();
  if (prm_.get_bool("Output/Plots"))
    draw_plots(dir(), run_.file("timeseries.csv"), columns_, plots);
  run_.finish("completed");
  std::fprintf(stderr, "completed %ld steps; outputs in %s\n", sim_.step, dir().c_str());
}

} // namespace mesogran::app
