#include "apps/scenes/tilt.hpp"

#include "apps/scenes/meso_run.hpp"

#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>

#include "analysis/grain_stress.hpp"
#include "analysis/slope.hpp"
#include "apps/scenes/common.hpp"
#include "apps/scenes/tilt_outputs.hpp"
#include "base/error.hpp"
#include "dem/contacts.hpp"

namespace mesogran::app {

using dealii::Patterns::Double;
using dealii::Patterns::Integer;

constexpr int kLayers = 5;

void declare_tilt(dealii::ParameterHandler& ph) {
  ph.declare_entry("Scene", "tilt", dealii::Patterns::Selection("tilt"),
                   "Scene type; mandatory in a scene file", true);
  SampleSection::Defaults
      d; // the small dense pbc default: half the thesis's cell in each direction
  d.count = "1250";
  d.mean_radius = "5.4e-3";
  d.size_ratio = "1.98";
  d.aspect = "0.96";
  d.density = "3000";
  d.thickness = "0.01435";
  // pbc: particle/wall 35 deg (Table 5.2; rbc files set 0, Table 5.1)
  declare_dem_sections(ph, d, "35");
  // Small default: a faster deposition. Under gravity the unbalanced force lingers at 1e-3 to
  // 1e-2 for a million steps (slow creep of the deposit), so the default asks for 1e-2, as
  // YADE users do for gravity deposits.
  declare_preparation(ph, false, "0.3", "1e-2", "3000000");
  ph.enter_subsection("Tilt");
  ph.declare_entry("Boundary", "pbc", dealii::Patterns::Selection("rbc|pbc"),
                   "rbc: rigid box prepared by radius growth (§5.1.1); pbc: periodic in x, "
                   "prepared by gravity deposition (§5.1.3); the growth entries of Preparation "
                   "apply to rbc only");
  ph.declare_entry("Gravity", "9.81", Double(0), "Magnitude of gravity [m/s^2]");
  ph.declare_entry("Tilt rate", "5", Double(0),
                   "Angular velocity of the gravity vector [deg/s] (thesis: rbc 0.18, pbc 0.5; "
                   "the small default's 5 keeps the 1-deg median of I below 1e-4 up to 20 deg)");
  ph.declare_entry("Final angle", "40", Double(0, 89),
                   "The test ends at this slope angle [deg] (rbc 50, pbc 40)");
  ph.declare_entry("Box width", "0.625", Double(0),
                   "pbc: width of the periodic cell, the cloud is spread over it (thesis 1.25); "
                   "0: the cloud's own width [m]");
  ph.declare_entry("Box height", "0.9", Double(0),
                   "pbc: height of the box the cloud is poured from (thesis 1.20); 0: the "
                   "cloud's own height [m]");
  ph.declare_entry("Top wall lift", "5", Double(0),
                   "rbc: the top wall is lifted by this many mean radii (§5.1.2) [-]");
  ph.declare_entry("Lift speed", "0.05", Double(0),
                   "rbc: speed of the top wall while the unbalanced force is below the "
                   "tolerance (it waits otherwise) [m/s]");
  ph.declare_entry("Unbalanced force tolerance", "1e-4", Double(0),
                   "Settling under gravity and the lift go on while the unbalanced force "
                   "(2.30) is below this (thesis 1e-5) [-]");
  ph.declare_entry("Settle steps", "20000", Integer(0),
                   "rbc: at least this many steps under gravity before the lift [-]");
  ph.declare_entry("Maximum settle steps", "2000000", Integer(1),
                   "Give up waiting for the unbalanced force after this many steps [-]");
  ph.declare_entry("Fix tolerance", "0.02", Double(0),
                   "Grains within this fraction of their radius of the bottom wall are fixed "
                   "[-]");
  ph.declare_entry("Inertial threshold", "1e-3", Double(0),
                   "The quasi-static regime ends when the inertial number (5.1, 5.2) exceeds "
                   "this [-] (thesis 1e-3)");
  ph.declare_entry("Transition rows", "5", Integer(1),
                   "The first crossing (summary: first_crossing_deg, the progress line): I above "
                   "the threshold for this many consecutive timeseries rows [-]");
  ph.declare_entry("Transition window", "1", Double(0),
                   "The transition angle (summary: transition_angle_deg) is the first angle whose "
                   "rows over the next window degrees have a median I above the threshold: a slip "
                   "that settles again is not the transition (0: the first crossing) [deg]");
  declare_tilt_outputs(ph);
  ph.leave_subsection();
  declare_output(ph);
  // Off by default in the tilt: it costs about as much as the engine on small samples.
  declare_meso(
      ph, {"slope angle [deg]", "1e-4", "false", "0", "7.5, 15, 20", "7.5, 18", "1", "current"});
}

namespace {

std::vector<std::string> columns() {
  std::vector<std::string> c = {"step",
                                "time",
                                "phase",
                                "slope_angle_deg",
                                "kinetic_energy",
                                "elastic_energy",
                                "plastic_dissipation",
                                "damping_dissipation",
                                "external_work",
                                "energy_residual",
                                "unbalanced_force",
                                "n_contacts",
                                "coordination",
                                "packing_height",
                                "porosity_phi80",
                                "v_surface",
                                "v_bottom",
                                "pressure_5_1",
                                "shear_rate_5_2",
                                "inertial_number",
                                "top_wall_force",
                                "dt"};
  for (int k = 1; k <= kLayers; ++k) {
    c.push_back("q_layer" + std::to_string(k));
    c.push_back("p_layer" + std::to_string(k));
  }
  return c;
}

enum Phase { kPrepare = 0, kSettle = 1, kLift = 2, kTilt = 3 };

struct Geometry {
  double x0, x1, bottom;
};

Geometry geometry(const dem::Simulation& sim) {
  Geometry g{0, 0, 0};
  for (const auto& w : sim.walls) {
    if (w.name == "bottom") g.bottom = w.position;
    if (w.name == "left") g.x0 = w.position;
    if (w.name == "right") g.x1 = w.position;
  }
  if (sim.cell.periodic_x) g.x0 = 0, g.x1 = sim.cell.width(0);
  return g;
}

// Free surface of the layer and its phi_80 porosity (5.4).
struct Layer {
  Geometry geometry;
  analysis::FreeSurface surface;
  double phi80;
};
Layer layer_of(const dem::Simulation& sim) {
  const Geometry g = geometry(sim);
  const auto fs = analysis::free_surface(sim, g.bottom, g.x0, g.x1);
  return {g, fs, analysis::strip_porosity(sim, g.x0, g.x1, g.bottom, g.bottom + 0.8 * fs.height)};
}

// Fixes the grains touching the bottom wall to it (§5.1.2): all DOFs blocked, at rest.
long fix_bottom_grains(dem::Simulation& sim, double tolerance) {
  const double bottom = geometry(sim).bottom;
  long n = 0;
  auto& g = sim.grains;
  for (std::size_t i = 0; i < g.size(); ++i)
    if (g.y[i] - g.r[i] - bottom < tolerance * g.r[i]) {
      g.blocked[i] = dem::kBlockAll;
      g.vx[i] = g.vy[i] = g.w[i] = 0;
      ++n;
    }
  return n;
}

// The Tilt section, read and checked once (angles in radians).
struct TiltSection {
  bool periodic = true;
  double gravity = 9.81, rate = 0, final_angle = 0; // m/s^2, rad/s, rad
  double lift = 0, lift_speed = 0;                  // mean radii, m/s
  double ufb_tol = 0, fix_tol = 0, threshold = 0, transition_window = 0;
  long settle_min = 0, settle_max = 0, transition_rows = 0;
  double box_width = 0, box_height = 0; // pbc: the cell the cloud is spread over, m

  static TiltSection parse(const SceneParameters& prm) {
    const double deg = M_PI / 180;
    TiltSection t;
    t.periodic = prm.get("Tilt/Boundary") == "pbc";
    t.gravity = prm.positive("Tilt/Gravity");
    t.rate = prm.positive("Tilt/Tilt rate") * deg;
    t.final_angle = prm.positive("Tilt/Final angle") * deg;
    t.lift = prm.positive("Tilt/Top wall lift", true);
    t.lift_speed = prm.positive("Tilt/Lift speed");
    t.ufb_tol = prm.positive("Tilt/Unbalanced force tolerance");
    t.settle_min = prm.get_integer("Tilt/Settle steps");
    t.settle_max = prm.get_integer("Tilt/Maximum settle steps");
    t.fix_tol = prm.positive("Tilt/Fix tolerance", true);
    t.threshold = prm.positive("Tilt/Inertial threshold");
    t.transition_rows = prm.get_integer("Tilt/Transition rows");
    t.transition_window = prm.get_double("Tilt/Transition window");
    if (t.periodic) {
      t.box_width = prm.positive("Tilt/Box width", true);
      t.box_height = prm.positive("Tilt/Box height", true);
    }
    return t;
  }
};

// pbc: the cloud spread over the cell width and poured from the box height (§5.1.3); the side
// walls give way to a periodic x.
void make_periodic_cell(const SceneParameters& prm, const TiltSection& t, dem::Simulation& sim) {
  const double W = t.box_width, Hb = t.box_height;
  const Geometry g0{sim.walls[0].position, sim.walls[1].position, sim.walls[2].position};
  const double sx = W > 0 ? W / (g0.x1 - g0.x0) : 1.0;
  const double sy = Hb > 0 ? Hb / (sim.walls[3].position - g0.bottom) : 1.0;
  if (sx < 1 || sy < 1)
    throw prm.invalid(sx < 1 ? "Tilt/Box width" : "Tilt/Box height",
                      "the cloud of this many grains needs a larger box");
  for (std::size_t i = 0; i < sim.grains.size(); ++i) {
    sim.grains.x[i] = g0.x0 + sx * (sim.grains.x[i] - g0.x0);
    sim.grains.y[i] = g0.bottom + sy * (sim.grains.y[i] - g0.bottom);
  }
  const double top = g0.bottom + sy * (sim.walls[3].position - g0.bottom);
  sim.walls.erase(sim.walls.begin(), sim.walls.begin() + 2); // left, right
  sim.walls[1].position = top;
  sim.cell.periodic_x = true;
  sim.cell.h << sx * (g0.x1 - g0.x0), 0.0, 0.0, top - g0.bottom;
  sim.cell.origin = Eigen::Vector2d(g0.x0, g0.bottom);
  sim.gravity.magnitude = t.gravity;
}

// The tilt's figures; the layers' q-p paths up to qp_upto degrees (the transition).
std::vector<PlotSpec> tilt_plots(double qp_upto) {
  std::vector<std::string> qs, ps;
  for (int k = 1; k <= kLayers; ++k) {
    qs.push_back("q_layer" + std::to_string(k));
    ps.push_back("p_layer" + std::to_string(k));
  }
  PlotSpec inertial{"inertial_number.png",
                    "Inertial number (5.1, 5.2; thesis Fig. 5.5)",
                    "slope_angle_deg",
                    {"inertial_number"},
                    "slope angle [deg]",
                    "I [-]",
                    "phase",
                    kTilt};
  inertial.log_y = true;
  PlotSpec qp{"layer_q_p.png",
              "Layer q-p paths up to the transition (5.3; thesis Fig. 5.7, layer 1 on top)",
              "p_layer1",
              qs,
              "p [Pa]",
              "q [Pa]",
              "phase",
              kTilt};
  qp.xs = ps;
  // The quasi-static path, up to the transition (after it the layers flow; thesis Fig. 5.7).
  qp.upto_column = "slope_angle_deg";
  qp.upto_value = qp_upto;
  return {inertial,
          {"kinetic_energy.png",
           "Kinetic energy (thesis Fig. 5.15)",
           "slope_angle_deg",
           {"kinetic_energy"},
           "slope angle [deg]",
           "energy [J]",
           "phase",
           kTilt},
          {"energies.png",
           "Energies since the start of the tilt",
           "slope_angle_deg",
           {"kinetic_energy", "elastic_energy", "plastic_dissipation", "damping_dissipation",
            "external_work", "energy_residual"},
           "slope angle [deg]",
           "energy [J]",
           "phase",
           kTilt},
          {"porosity_phi80.png",
           "phi_80 porosity (5.4; thesis Fig. 5.10)",
           "slope_angle_deg",
           {"porosity_phi80"},
           "slope angle [deg]",
           "porosity [-]",
           "phase",
           kTilt},
          qp};
}

// A row of timeseries.csv: the state, the free surface and phi80 (5.4), the inertial number
// (5.1, 5.2) and the q, p of the five layers (5.3), layer 1 on top.
io::Row tilt_row(const dem::Simulation& sim, io::SceneState& scene,
                 const std::vector<std::string>& cols, int phase, double density, double gmag,
                 int top) {
  const double deg = M_PI / 180;
  const auto [g, fs, phi80] = layer_of(sim);
  const auto in = analysis::slope_inertial_number(fs, phi80, density, gmag, scene["dmean"]);
  const auto contacts = dem::active_contacts(sim);
  const auto moments = analysis::grain_stress_moments(sim, contacts);
  const double ly0 = scene["layer_y1"] > 0 ? scene["layer_y0"] : g.bottom;
  const double ly1 = scene["layer_y1"] > 0 ? scene["layer_y1"] : g.bottom + fs.height;
  const auto layers = analysis::layer_stresses(sim, moments, ly0, ly1, g.x1 - g.x0, kLayers);
  io::Row r(cols);
  r["phase"] = phase;
  r["slope_angle_deg"] = sim.gravity.angle / deg;
  put_state_columns(r, sim);
  r["packing_height"] = fs.height;
  r["porosity_phi80"] = phi80;
  r["v_surface"] = fs.v_surface;
  r["v_bottom"] = fs.v_bottom;
  r["pressure_5_1"] = in.pressure;
  r["shear_rate_5_2"] = in.shear_rate;
  r["inertial_number"] = in.value;
  r["top_wall_force"] = top >= 0 ? sim.walls[static_cast<std::size_t>(top)].force_normal : 0.0;
  r["dt"] = sim.dt;
  for (int k = 0; k < kLayers; ++k) { // layer 1 is the top one, as in thesis Fig. 5.7
    const auto inv = analysis::invariants(layers[static_cast<std::size_t>(kLayers - 1 - k)].sigma);
    r["q_layer" + std::to_string(k + 1)] = inv.q;
    r["p_layer" + std::to_string(k + 1)] = inv.p;
  }
  return r;
}

// The first crossing of the inertial threshold held for Tilt/Transition rows rows, from the
// rows of the tilt as they are written (scene's transition_deg, above_rows, above_since_deg).
void track_transition(io::SceneState& scene, io::Row& r, const TiltSection& tilt) {
  if (scene["transition_deg"] >= 0) return;
  if (r["inertial_number"] > tilt.threshold) {
    if (scene["above_rows"] == 0) scene["above_since_deg"] = r["slope_angle_deg"];
    scene["above_rows"] += 1;
    if (scene["above_rows"] >= static_cast<double>(tilt.transition_rows)) {
      scene["transition_deg"] = scene["above_since_deg"];
      std::fprintf(stderr, "\ninertial transition: I > %.1e from %.2f deg\n", tilt.threshold,
                   scene["transition_deg"]);
    }
  } else {
    scene["above_rows"] = 0;
  }
}

// Writes summary.json of a finished tilt (last: the final row; angle_outputs: what
// TiltOutputs::finish wrote; meso finished); returns the transition angle by the window rule
// (NaN if none).
double write_tilt_summary(const SceneRun& run, const dem::Simulation& sim, io::SceneState& scene,
                          const TiltSection& tilt, const nlohmann::json& angle_outputs,
                          const MesoRecorder& meso, io::Row last,
                          std::chrono::steady_clock::time_point t0) {
  const double deg = M_PI / 180;
  const bool periodic = tilt.periodic;
  nlohmann::json s;
  s["scene"] = "tilt";
  describe_validity(s, run);
  s["boundary"] = periodic ? "pbc" : "rbc";
  s["grains"] = sim.grains.size();
  s["fixed_grains"] = scene["fixed"];
  s["mean_radius"] = 0.5 * scene["dmean"];
  s["porosity_phi80_start"] = scene["porosity_start"];
  s["porosity_phi80_end"] = last["porosity_phi80"];
  // The transition over a window of angle (Tilt/Transition window), from the rows written.
  const io::CsvTable tilt_rows = io::CsvTable(run.file("timeseries.csv")).where("phase", kTilt);
  const std::vector<double> tilt_angle = tilt_rows.column("slope_angle_deg"),
                            tilt_inertial = tilt_rows.column("inertial_number");
  const double first_crossing = scene["transition_deg"] >= 0 ? scene["transition_deg"] : NAN;
  const double windowed = tilt.transition_window > 0
                              ? analysis::transition_angle(tilt_angle, tilt_inertial,
                                                           tilt.threshold, tilt.transition_window)
                              : first_crossing;
  const auto number = [](double v) {
    return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
  };
  s["transition_angle_deg"] = number(windowed);
  s["first_crossing_deg"] = number(first_crossing);
  s["transition_window_deg"] = tilt.transition_window;
  // The quasi-static level: the largest 1-degree median of I below 20 degrees.
  s["quasi_static_inertial_to_20deg"] =
      number(analysis::quasi_static_inertial(tilt_angle, tilt_inertial, 20.0));
  s["inertial_threshold"] = tilt.threshold;
  s["final_angle_deg"] = sim.gravity.angle / deg;
  s["steps"] = sim.step;
  s["angle_outputs"] = angle_outputs;
  if (meso.enabled()) {
    s["meso_snapshots"] = meso.snapshots();
    s["bursts"] = meso.bursts();
    s["meso"] = meso.summary();
  }
  s["wall_seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  io::write_atomically(run.file("summary.json"), s.dump(2) + "\n");
  if (std::isfinite(windowed))
    std::fprintf(stderr, "inertial transition at %.2f deg (median I over %g deg > %.1e)\n",
                 windowed, tilt.transition_window, tilt.threshold);
  else
    std::fprintf(stderr, "no inertial transition up to %.1f deg (I <= %.1e)\n",
                 sim.gravity.angle / deg, tilt.threshold);

  return windowed;
}

// The preparation of a tilt: the periodic cell (its porosity read as phi80) or the servo of
// the box walls, and the preparation's damping.
dem::PreparationSpec tilt_preparation(const SceneParameters& prm, const TiltSection& tilt,
                                      double density, dem::MassModel model, dem::Simulation& sim) {
  dem::PreparationSpec spec = preparation_spec(prm, tilt.periodic, density, model);
  if (tilt.periodic) {
    make_periodic_cell(prm, tilt, sim);
    spec.porosity = [](const dem::Simulation& s) { return layer_of(s).phi80; };
  } else {
    for (auto& w : sim.walls) {
      w.max_speed = prm.positive("Preparation/Wall max speed");
      w.servo_gain = prm.positive("Preparation/Servo gain");
    }
  }
  sim.local_damping = prm.get_double("Preparation/Local damping");
  return spec;
}

// The top wall's lift (§5.1.2): towards target, m, only while the packing stays in
// equilibrium.
void drive_lift(dem::Simulation& sim, int top, const TiltSection& tilt, double target) {
  auto& w = sim.walls[static_cast<std::size_t>(top)];
  const bool calm = sim.unbalanced_force() < tilt.ufb_tol;
  w.control = dem::WallControl::kVelocity;
  w.velocity = calm ? std::min(tilt.lift_speed, (target - w.position) / sim.dt) : 0.0;
}

// The progress line's phase: the preparation's own phase, then settling, lift and tilt.
std::string tilt_phase_label(int phase, const SceneRun& run) {
  switch (phase) {
  case kPrepare:
    return dem::phase_name(run.preparation().phase);
  case kSettle:
    return "settling";
  case kLift:
    return "lift";
  default:
    return "tilt";
  }
}

} // namespace

int run_tilt(const SceneParameters& prm, const RunOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  dem::Simulation sim;
  const TiltSection tilt = TiltSection::parse(prm);
  const bool periodic = tilt.periodic;
  const DemSections sections = DemSections::parse(prm);
  const double density = sections.sample.grains.density;
  const auto model = sections.sample.grains.mass_model;
  build_sample(sections.sample, sim,
               periodic ? 0.0 : prm.get_double("Preparation/Expected porosity"));
  sections.contact.apply(sim);
  sections.time.apply(sim);
  const double deg = M_PI / 180;
  const double gmag = tilt.gravity, rate = tilt.rate, final_angle = tilt.final_angle;
  const long ts_every = prm.get_integer("Output/Timeseries interval");
  const double test_friction = sim.law.friction, test_damping = sim.local_damping;
  const dem::PreparationSpec spec = tilt_preparation(prm, tilt, density, model, sim);
  sim.threads = std::max(1, opt.threads);
  sim.initialize(sections.sample.overlap_tolerance);

  io::SceneState scene{{"phase", kPrepare},  {"phase_steps", 0},      {"top_target", 0},
                       {"layer_y0", 0},      {"layer_y1", 0},         {"transition_deg", -1},
                       {"above_rows", 0},    {"above_since_deg", -1}, {"fixed", 0},
                       {"porosity_start", 0}};
  TiltOutputs outputs(prm, scene);
  const auto cols = columns();
  SceneRun run(prm, opt, sim, scene, cols, periodic ? "periodic-x" : "a wall box");
  MesoRecorder meso(prm);
  meso.check_increment(prm, rate * sim.dt / deg);
  if (opt.check_only) return 0; // every input is valid; nothing was written
  run.open();
  meso.open(run.dir(), run.resumed(), run.resumed_checkpoint());
  run.add_checkpoint_state([&meso](io::H5File& f) { meso.save_state(f); });
  run.before_checkpoint([&meso] { meso.settle(); });
  run.start_preparation(spec);
  scene.emplace("dmean", mean_diameter(sim.grains)); // final after the preparation
  const int top = sim.wall_index("top");

  auto measures = [&](int phase) { return tilt_row(sim, scene, cols, phase, density, gmag, top); };

  auto write_outputs = [&] { // depth profiles and sliding-index maps due at this angle
    const double a = sim.gravity.angle / deg;
    if (!outputs.due(a)) return;
    const Layer L = layer_of(sim);
    outputs.write(run.dir(), sim, a, L.surface, L.geometry.x0, L.geometry.x1, density, gmag,
                  scene["dmean"]);
  };
  auto enter = [&](Phase p) {
    scene["phase"] = p;
    scene["phase_steps"] = 0;
  };
  auto start_gravity = [&] { // after the preparation: §5.1.2 steps (b) and (c)
    scene["dmean"] = mean_diameter(sim.grains);
    sim.law.friction = test_friction;
    sim.local_damping = test_damping;
    sim.gravity.magnitude = gmag;
    sim.gravity.angle = 0;
    for (auto& w : sim.walls) {
      w.control = dem::WallControl::kFixed;
      w.velocity = 0;
    }
    scene["fixed"] = static_cast<double>(fix_bottom_grains(sim, tilt.fix_tol));
    std::fprintf(stderr, "gravity on, %.0f grains fixed to the bottom\n", scene["fixed"]);
    if (periodic || top < 0) {
      enter(kTilt);
    } else {
      scene["top_target"] =
          sim.walls[static_cast<std::size_t>(top)].position + tilt.lift * 0.5 * scene["dmean"];
      enter(kSettle);
    }
  };
  auto start_tilt = [&] {
    const Layer L = layer_of(sim);
    // Five layers of equal thickness between the fixed grains and the free surface, fixed in
    // space for the whole tilt (thesis Fig. 5.7a).
    scene["layer_y0"] = L.surface.fixed_top;
    scene["layer_y1"] = L.geometry.bottom + L.surface.height;
    scene["porosity_start"] = L.phi80;
    sim.gravity.rate = rate;
    sim.gravity.angle_max = final_angle;
    sim.update_timestep();
    sim.reset_energy(); // the balance is reported over the tilt
    run.snapshot();
    write_outputs();
    std::fprintf(stderr, "tilting at %.3g deg/s to %.1f deg; packing height %.4f m, phi80 %.4f\n",
                 rate / deg, final_angle / deg, L.surface.height, scene["porosity_start"]);
  };
  // A resume may move the end of the tilt (Tilt/Final angle): the rotation follows it.
  if (run.resumed() && scene["phase"] == kTilt) sim.gravity.angle_max = final_angle;
  if (!run.resumed()) {
    if (run.load_sample()) {
      sim.initialize(1.0);
      start_gravity();
      if (scene["phase"] == kTilt) start_tilt();
    } else {
      run.snapshot();
    }
  }

  auto step = [&]() -> bool {
    const int phase = static_cast<int>(scene["phase"]);
    if (phase == kPrepare) {
      if (run.advance_preparation()) {
        start_gravity();
        if (scene["phase"] == kTilt) start_tilt();
      }
      if (sim.step % ts_every == 0) run.row(measures(kPrepare));
      return true;
    }
    if (phase == kTilt && sim.gravity.angle >= final_angle) return false;
    const bool measured = (sim.step + 1) % ts_every == 0;
    if (phase == kLift) drive_lift(sim, top, tilt, scene["top_target"]);
    sim.advance(measured);
    scene["phase_steps"] += 1;
    if (phase == kTilt) {
      meso.after_step(sim, sim.gravity.angle / deg, rate * sim.dt / deg);
      write_outputs();
    }
    if (phase == kSettle && sim.last_step_measured() &&
        ((scene["phase_steps"] >= static_cast<double>(tilt.settle_min) &&
          sim.unbalanced_force() < tilt.ufb_tol) ||
         scene["phase_steps"] >= static_cast<double>(tilt.settle_max)))
      enter(kLift);
    if (phase == kLift) {
      auto& w = sim.walls[static_cast<std::size_t>(top)];
      const bool there = w.position >= scene["top_target"] - 1e-12;
      if ((there && sim.last_step_measured() && sim.unbalanced_force() < tilt.ufb_tol) ||
          scene["phase_steps"] >= static_cast<double>(tilt.settle_max)) {
        w.control = dem::WallControl::kFixed;
        w.velocity = 0;
        enter(kTilt);
        start_tilt();
      }
    }
    if (sim.step % ts_every == 0) {
      auto r = measures(phase);
      run.row(r);
      if (phase == kTilt) track_transition(scene, r, tilt);
    }
    return true;
  };
  auto fraction = [&] { return scene["phase"] == kTilt ? sim.gravity.angle / final_angle : 0.0; };
  auto phase_label = [&] { return tilt_phase_label(static_cast<int>(scene["phase"]), run); };
  const int rc = run.loop(step, fraction, phase_label);
  if (rc != 0) return rc;

  io::Row last = measures(kTilt);
  const nlohmann::json angle_outputs = outputs.finish(run.dir(), prm.get_bool("Output/Plots"));
  meso.finish(sim);
  const double windowed =
      write_tilt_summary(run, sim, scene, tilt, angle_outputs, meso, std::move(last), t0);
  run.complete(tilt_plots(std::isfinite(windowed) ? windowed : sim.gravity.angle / deg));
  return 0;
}

} // namespace mesogran::app
