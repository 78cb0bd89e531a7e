#include "apps/scenes/compression.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "apps/plots.hpp"
#include "apps/run_directory.hpp"
#include "apps/scenes/common.hpp"
#include "dem/error.hpp"
#include "dem/io/checkpoint.hpp"
#include "dem/io/output.hpp"

namespace mesogran::app {

using dealii::Patterns::Double;
using dealii::Patterns::Integer;

void declare_compression(dealii::ParameterHandler& ph) {
  ph.declare_entry("Scene", "compression", dealii::Patterns::Selection("compression"),
                   "Scene type; mandatory in a scene file", true);
  declare_sample(ph);
  declare_contact(ph);
  declare_time(ph);
  ph.enter_subsection("Loading");
  ph.declare_entry("Confining pressure", "1e5", Double(),
                   "sigma_0 of the isotropic preparation and the lateral walls [Pa]");
  ph.declare_entry("Preparation friction angle", "0", Double(),
                   "Grain friction during preparation: 0 gives a dense sample [deg]");
  ph.declare_entry("Preparation local damping", "0.3", Double(),
                   "Cundall damping during preparation only [-]");
  ph.declare_entry("Wall max speed", "0.2", Double(), "Speed cap of the servo walls [m/s]");
  ph.declare_entry("Servo gain", "0.3", Double(),
                   "Fraction of the force gap closed per step, over the wall stiffness [-]");
  ph.declare_entry("Pressure tolerance", "0.01", Double(),
                   "Preparation ends when every wall stress is within this of sigma_0 [-]");
  ph.declare_entry("Unbalanced force tolerance", "1e-4", Double(),
                   "... and the unbalanced force (Eq. 2.30) is below this [-]");
  ph.declare_entry("Maximum preparation steps", "400000", Integer(1),
                   "Give up preparing after this many steps [-]");
  ph.declare_entry(
      "Axial strain rate", "0.1", Double(),
      "Top wall speed / height [1/s]; 0.1 keeps the inertial number near 4e-4 for S2 grains");
  ph.declare_entry("Final axial strain", "0.1", Double(), "End of the axial compression [-]");
  ph.leave_subsection();
  declare_output(ph);
}

namespace {

const std::vector<std::string> kColumns = {"step",
                                           "time",
                                           "phase",
                                           "axial_strain",
                                           "lateral_strain",
                                           "volumetric_strain",
                                           "deviatoric_strain",
                                           "sxx",
                                           "syy",
                                           "p",
                                           "q",
                                           "kinetic_energy",
                                           "elastic_energy",
                                           "plastic_dissipation",
                                           "damping_dissipation",
                                           "external_work",
                                           "energy_residual",
                                           "unbalanced_force",
                                           "n_contacts",
                                           "coordination",
                                           "porosity",
                                           "inertial_number",
                                           "dt"};

struct Box2 {
  double width, height;
};

double wall_stress_mean(const dem::Simulation& sim, int axis) {
  double s = 0;
  int n = 0;
  for (const auto& w : sim.walls)
    if (w.axis == axis) s += w.stress, ++n;
  return n ? s / n : 0.0;
}

std::vector<double> row_of(const dem::Simulation& sim, int phase, const Box2& ref,
                           double mean_diameter, double density) {
  const double W = sim.extent(0), H = sim.extent(1);
  const double ea = (ref.height - H) / ref.height,
               el = (ref.width - W) / ref.width; // (3.1-3.4), compression +
  const double sxx = wall_stress_mean(sim, 0), syy = wall_stress_mean(sim, 1);
  const double p = 0.5 * (sxx + syy), q = std::fabs(syy - sxx);
  double vtop = 0, vbot = 0;
  for (const auto& w : sim.walls)
    if (w.axis == 1) (w.side < 0 ? vtop : vbot) = w.velocity;
  const double rate = std::fabs(vtop - vbot) / H;
  const double inertial = p > 0 ? rate * mean_diameter / std::sqrt(p / density) : 0.0; // (2.5)
  const auto& e = sim.energy;
  return {static_cast<double>(sim.step),
          sim.time,
          static_cast<double>(phase),
          ea,
          el,
          ea + el,
          0.5 * std::fabs(ea - el),
          sxx,
          syy,
          p,
          q,
          e.kinetic,
          e.elastic,
          e.plastic,
          e.damping,
          e.external_work(),
          e.residual(),
          sim.unbalanced_force(),
          static_cast<double>(sim.forces.contacts + sim.forces.wall_contacts),
          sim.coordination(),
          sim.porosity(),
          inertial,
          sim.dt};
}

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

int run_compression(const SceneParameters& prm, const RunOptions& opt) {
  // Everything that can be wrong in the input is checked before anything is written.
  dem::Simulation sim;
  build_sample(prm, sim);
  apply_contact(prm, sim);
  apply_time(prm, sim);
  const double p0 = prm.positive("Loading/Confining pressure");
  const double prep_phi = prm.positive("Loading/Preparation friction angle", true);
  const double prep_damping = prm.positive("Loading/Preparation local damping", true);
  const double vmax = prm.positive("Loading/Wall max speed");
  const double gain = prm.positive("Loading/Servo gain");
  const double ptol = prm.positive("Loading/Pressure tolerance");
  const double ufb_tol = prm.positive("Loading/Unbalanced force tolerance");
  const long max_prep = prm.get_integer("Loading/Maximum preparation steps");
  const double rate = prm.positive("Loading/Axial strain rate");
  const double final_strain = prm.positive("Loading/Final axial strain");
  const long ts_every = prm.get_integer("Output/Timeseries interval");
  const long snap_every = prm.get_integer("Output/Snapshot interval");
  const long ckpt_every = prm.get_integer("Output/Checkpoint interval");
  if (prep_damping >= 1) throw prm.invalid("Loading/Preparation local damping", "must be below 1");
  const double test_friction = sim.law.friction, test_damping = sim.local_damping;
  double dmean = 0;
  for (double r : sim.grains.r)
    dmean += 2 * r;
  dmean /= static_cast<double>(sim.grains.size());
  const double density = prm.get_double("Sample/Density");
  for (auto& w : sim.walls) {
    w.max_speed = vmax;
    w.servo_gain = gain;
    w.control = dem::WallControl::kStress;
    w.target_stress = p0;
  }
  sim.law.friction = std::tan(prep_phi * M_PI / 180.0);
  sim.local_damping = prep_damping;
  sim.threads = std::max(1, opt.threads);
  sim.initialize(prm.positive("Sample/Overlap tolerance", true));

  const std::string dir = opt.resume_dir.empty() ? opt.out_dir : opt.resume_dir;
  RunDirectory run(dir);
  io::write_atomically(run.file("parameters.prm"), prm.to_prm());
  // Strains are measured from the initial cloud during preparation (compaction), then from
  // the prepared sample (H0, W0) during the axial test.
  io::SceneState scene{{"phase", 0},
                       {"H0", sim.extent(1)},
                       {"W0", sim.extent(0)},
                       {"snapshots", 0},
                       {"prep_steps", 0}};
  const std::string ckpt = run.file("checkpoint.h5");
  if (!opt.resume_dir.empty()) {
    io::load_checkpoint(ckpt, sim, scene);
    if (opt.threads > 0) sim.threads = opt.threads; // exact continuation needs the same count
    truncate_timeseries(run.file("timeseries.csv"), sim.step);
    std::fprintf(stderr, "resumed %s at step %ld (phase %d)\n", dir.c_str(), sim.step,
                 static_cast<int>(scene["phase"]));
  }
  io::TimeSeries ts(run.file("timeseries.csv"), kColumns, !opt.resume_dir.empty());
  io::SnapshotSeries snaps(dir);
  snaps.resume(static_cast<std::size_t>(scene["snapshots"]));
  install_stop_handlers();
  Progress progress(opt.progress);

  auto checkpoint = [&] {
    scene["snapshots"] = static_cast<double>(snaps.count());
    io::save_checkpoint(sim, scene, ckpt);
  };
  auto snapshot = [&] {
    snaps.write(sim);
    scene["snapshots"] = static_cast<double>(snaps.count());
  };
  auto start_axial = [&] {
    scene["phase"] = 1;
    scene["H0"] = sim.extent(1);
    scene["W0"] = sim.extent(0);
    sim.law.friction = test_friction;
    sim.local_damping = test_damping;
    dem::start_axial_compression(sim, rate);
    sim.reset_energy(); // the balance is reported over the axial test (thesis Fig. 4.5)
  };

  try {
    if (opt.resume_dir.empty()) snapshot();
    while (true) {
      const int phase = static_cast<int>(scene["phase"]);
      const Box2 ref = Box2{scene["W0"], scene["H0"]};
      if (phase == 0) {
        bool ok = sim.unbalanced_force() < ufb_tol && sim.step > 0;
        for (const auto& w : sim.walls)
          ok = ok && std::fabs(w.stress - p0) < ptol * p0;
        if (ok || scene["prep_steps"] >= static_cast<double>(max_prep)) {
          if (!ok)
            std::fprintf(
                stderr,
                "warning: preparation stopped after %ld steps without reaching equilibrium\n",
                max_prep);
          std::fprintf(stderr, "prepared: %zu grains, porosity %.4f, coordination %.3f, step %ld\n",
                       sim.grains.size(), sim.porosity(), sim.coordination(), sim.step);
          snapshot();
          start_axial();
          continue;
        }
        scene["prep_steps"] += 1;
      } else if ((ref.height - sim.extent(1)) / ref.height >= final_strain) {
        break;
      }
      sim.advance((sim.step + 1) % ts_every == 0);
      if (sim.step % ts_every == 0) ts.row(row_of(sim, phase, ref, dmean, density));
      if (snap_every > 0 && sim.step % snap_every == 0) snapshot();
      if (ckpt_every > 0 && sim.step % ckpt_every == 0) checkpoint();
      const double frac =
          phase == 0 ? 0.0 : (ref.height - sim.extent(1)) / ref.height / final_strain;
      progress.update(frac, sim.step, phase == 0 ? "preparation" : "axial");
      if (stop_requested()) {
        progress.done();
        checkpoint();
        run.finish("interrupted (checkpoint written at step " + std::to_string(sim.step) + ")");
        std::fprintf(stderr, "interrupted: checkpoint written; continue with --resume %s\n",
                     dir.c_str());
        return 3;
      }
    }
  } catch (const NumericalError& e) {
    progress.done();
    run.finish(std::string("failed: ") + e.what());
    std::fprintf(stderr, "error: %s\n", e.what());
    return 4;
  }
  progress.done();
  snapshot();
  checkpoint();
  if (prm.get_bool("Output/Plots")) {
    std::vector<PlotSpec> plots = {
        {"q_axial_strain.png",
         "Deviatoric stress",
         "axial_strain",
         {"q", "p"},
         "axial strain [-]",
         "stress [Pa]",
         "phase",
         1},
        {"volumetric_strain.png",
         "Volumetric strain (compression +)",
         "axial_strain",
         {"volumetric_strain"},
         "axial strain [-]",
         "volumetric strain [-]",
         "phase",
         1},
        {"energies.png",
         "Energy balance (axial test)",
         "axial_strain",
         {"kinetic_energy", "elastic_energy", "plastic_dissipation", "damping_dissipation",
          "external_work", "energy_residual"},
         "axial strain [-]",
         "energy [J]",
         "phase",
         1},
        {"preparation.png", "Preparation", "step", {"p", "q"}, "step", "stress [Pa]", "phase", 0}};
    draw_plots(dir, run.file("timeseries.csv"), kColumns, plots);
  }
  run.finish("completed");
  std::fprintf(stderr, "completed %ld steps; outputs in %s\n", sim.step, dir.c_str());
  return 0;
}

} // namespace mesogran::app
