#include "apps/scenes/biaxial.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "apps/scenes/common.hpp"
#include "apps/scenes/meso_run.hpp"
#include "base/error.hpp"

namespace mesogran::app {

using dealii::Patterns::Double;

void declare_biaxial(dealii::ParameterHandler& ph) {
  ph.declare_entry("Scene", "biaxial", dealii::Patterns::Selection("biaxial"),
                   "Scene type; mandatory in a scene file", true);
  SampleSection::Defaults d;
  d.count = "3200"; // the small dense S2 default: ~1 min on one core
  declare_dem_sections(ph, d);
  declare_preparation(ph, false);
  ph.enter_subsection("Loading");
  ph.declare_entry("Confining pressure", "1e5", Double(0),
                   "sigma_0 held by the lateral walls during the test [Pa] (thesis: 1e5)");
  ph.declare_entry("Axial strain rate", "0.1", Double(0),
                   "Top wall speed / current height [1/s] (thesis: 0.01; 0.1 keeps the inertial "
                   "number below 5e-4 for S2 grains)");
  ph.declare_entry("Final axial strain", "0.25", Double(0),
                   "End of the test, true strain ln(H0/H) [-]");
  ph.declare_entry("Critical state from", "0.15", Double(0),
                   "q/p and porosity are averaged from this axial strain to the end as the "
                   "critical state [-]");
  ph.declare_entry("Wall max speed", "0.2", Double(0),
                   "Speed cap of the lateral servo walls [m/s]");
  ph.declare_entry("Servo gain", "0.3", Double(0),
                   "Fraction of the wall force gap closed per step, over the wall stiffness [-]");
  ph.leave_subsection();
  declare_meso(ph, {"axial strain [-]", "1e-6", "true", "0.15", "0.01, 0.05, 0.2",
                    "0.01, 0.05, 0.15", "5", "window"});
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

double wall_stress_mean(const dem::Simulation& sim, int axis) {
  double s = 0;
  int n = 0;
  for (const auto& w : sim.walls)
    if (w.axis == axis) s += w.stress, ++n;
  return n ? s / n : 0.0;
}

struct Reference {
  double width, height;
};

io::Row row_of(const dem::Simulation& sim, int phase, const Reference& ref, double dmean,
               double density) {
  const double W = sim.extent(0), H = sim.extent(1);
  // True (logarithmic) strains: their rates are the conjugates of the stresses in (3.5), and
  // ev = ea + el (3.2) stays the area change ln(A0/A) at the 25 % strains of the test.
  const double ea = std::log(ref.height / H), el = std::log(ref.width / W);
  const double sxx = wall_stress_mean(sim, 0), syy = wall_stress_mean(sim, 1);
  const double p = 0.5 * (sxx + syy), q = std::fabs(syy - sxx); // (3.1, 3.3)
  double vtop = 0, vbot = 0;
  for (const auto& w : sim.walls)
    if (w.axis == 1) (w.side < 0 ? vtop : vbot) = w.velocity;
  const double rate = std::fabs(vtop - vbot) / H;
  io::Row r(kColumns);
  r["phase"] = phase;
  r["axial_strain"] = ea;
  r["lateral_strain"] = el;
  r["volumetric_strain"] = ea + el;                  // (3.2)
  r["deviatoric_strain"] = 0.5 * std::fabs(ea - el); // (3.4)
  r["sxx"] = sxx;
  r["syy"] = syy;
  r["p"] = p;
  r["q"] = q;
  put_state_columns(r, sim);
  r["porosity"] = sim.porosity();
  r["inertial_number"] = p > 0 ? rate * dmean / std::sqrt(p / density) : 0.0; // (2.5)
  r["dt"] = sim.dt;
  return r;
}

// The figures a reader of the run wants first, from the rows of the test.
nlohmann::json summarise(const io::CsvTable& t, double critical_from) {
  const std::vector<double> ea = t.column("axial_strain"), ev = t.column("volumetric_strain"),
                            p = t.column("p"), q = t.column("q"),
                            plastic = t.column("plastic_dissipation"),
                            residual = t.column("energy_residual"), por = t.column("porosity"),
                            inertial = t.column("inertial_number");
  const std::size_t n = t.size();
  nlohmann::json s;
  double peak = 0, at_peak = 0, ev_max = -1e300, ev_at_max = 0, crit = 0, crit_por = 0, at10 = NAN;
  double res_max = 0, imax = 0, crit_ev = 0;
  long ncrit = 0;
  // The peak is taken on q/p averaged over a window of 1 % axial strain: a 1600-grain sample
  // has stress drops (bursts) that a single row would count as peaks.
  std::vector<double> ratios;
  for (std::size_t k = 0; k < n; ++k)
    ratios.push_back(p[k] > 0 ? q[k] / p[k] : 0.0);
  std::size_t a = 0, b = 0;
  double window_sum = 0;
  for (std::size_t k = 0; k < n; ++k) {
    while (b < n && ea[b] <= ea[k] + 0.005)
      window_sum += ratios[b++];
    while (ea[a] < ea[k] - 0.005)
      window_sum -= ratios[a++];
    const double smooth = window_sum / static_cast<double>(b - a);
    if (smooth > peak) peak = smooth, at_peak = ea[k];
  }
  for (std::size_t k = 0; k < n; ++k) {
    const double ratio = ratios[k];
    if (ev[k] > ev_max) ev_max = ev[k], ev_at_max = ea[k];
    if (ea[k] >= critical_from) crit += ratio, crit_por += por[k], crit_ev += ev[k], ++ncrit;
    if (std::isnan(at10) && ea[k] >= 0.1) at10 = ratio; // single row, as read off a plot
    if (ea[k] >= 0.01 && plastic[k] > 0)
      res_max = std::max(res_max, std::fabs(residual[k]) / plastic[k]);
    imax = std::max(imax, inertial[k]);
  }
  const std::size_t last = n - 1;
  s["peak_stress_ratio"] = peak; // over a 1 % strain window
  s["peak_single_row_stress_ratio"] = *std::max_element(ratios.begin(), ratios.end());
  s["axial_strain_at_peak"] = at_peak;
  s["stress_ratio_at_10pct"] = std::isnan(at10) ? nullptr : nlohmann::json(at10);
  s["critical_stress_ratio"] = ncrit ? crit / static_cast<double>(ncrit) : 0.0;
  s["critical_porosity"] = ncrit ? crit_por / static_cast<double>(ncrit) : 0.0;
  s["critical_volumetric_strain"] = ncrit ? crit_ev / static_cast<double>(ncrit) : 0.0;
  s["critical_state_rows"] = ncrit;
  s["final_stress_ratio"] = p[last] > 0 ? q[last] / p[last] : 0.0;
  s["max_contraction"] = ev_max;
  s["axial_strain_at_max_contraction"] = ev_at_max;
  s["final_volumetric_strain"] = ev[last];
  s["final_axial_strain"] = ea[last];
  s["max_residual_over_plastic"] = res_max;
  s["final_residual_over_plastic"] =
      plastic[last] > 0 ? std::fabs(residual[last]) / plastic[last] : 0.0;
  s["max_inertial_number"] = imax;
  return s;
}

// The biaxial test's figures; a loaded sample has no preparation rows to draw.
std::vector<PlotSpec> biaxial_plots(bool loaded) {
  std::vector<PlotSpec> plots = {{"q_axial_strain.png",
                                  "Deviatoric stress (thesis Fig. 4.3)",
                                  "axial_strain",
                                  {"q", "p"},
                                  "axial strain [-]",
                                  "stress [Pa]",
                                  "phase",
                                  1},
                                 {"volumetric_strain.png",
                                  "Volumetric strain, compression + (thesis Fig. 4.3)",
                                  "axial_strain",
                                  {"volumetric_strain"},
                                  "axial strain [-]",
                                  "volumetric strain [-]",
                                  "phase",
                                  1},
                                 {"energies.png",
                                  "Energies since the start of the test (thesis Fig. 4.5)",
                                  "axial_strain",
                                  {"kinetic_energy", "elastic_energy", "plastic_dissipation",
                                   "damping_dissipation", "external_work", "energy_residual"},
                                  "axial strain [-]",
                                  "energy [J]",
                                  "phase",
                                  1},
                                 {"kinetic_energy.png",
                                  "Kinetic energy (thesis Fig. 4.5, right axis)",
                                  "axial_strain",
                                  {"kinetic_energy"},
                                  "axial strain [-]",
                                  "energy [J]",
                                  "phase",
                                  1}};
  // A loaded sample has no preparation rows to draw.
  if (!loaded)
    plots.push_back(
        {"preparation.png", "Preparation", "step", {"p", "q"}, "step", "stress [Pa]", "phase", 0});
  return plots;
}

} // namespace

int run_biaxial(const SceneParameters& prm, const RunOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  // Everything that can be wrong in the input is checked before anything is written.
  dem::Simulation sim;
  const DemSections sections = DemSections::parse(prm);
  const double density = sections.sample.grains.density;
  const auto model = sections.sample.grains.mass_model;
  build_sample(sections.sample, sim, prm.get_double("Preparation/Expected porosity"));
  sections.contact.apply(sim);
  sections.time.apply(sim);
  dem::PreparationSpec spec = preparation_spec(prm, false, density, model);
  const double prep_damping = prm.get_double("Preparation/Local damping");
  const double p0 = prm.positive("Loading/Confining pressure");
  const double rate = prm.positive("Loading/Axial strain rate");
  const double final_strain = prm.positive("Loading/Final axial strain");
  const double critical_from = prm.get_double("Loading/Critical state from");
  const double vmax = prm.positive("Loading/Wall max speed");
  const double gain = prm.positive("Loading/Servo gain");
  const double prep_vmax = prm.positive("Preparation/Wall max speed");
  const double prep_gain = prm.positive("Preparation/Servo gain");
  const long ts_every = prm.get_integer("Output/Timeseries interval");
  const double test_friction = sim.law.friction, test_damping = sim.local_damping;
  for (auto& w : sim.walls)
    w.max_speed = prep_vmax, w.servo_gain = prep_gain;
  sim.local_damping = prep_damping;
  sim.threads = std::max(1, opt.threads);
  sim.initialize(sections.sample.overlap_tolerance);

  // Strains are measured from the prepared sample (H0, W0).
  io::SceneState scene{{"phase", 0}, {"H0", 0}, {"W0", 0}};
  SceneRun run(prm, opt, sim, scene, kColumns, "a wall box");
  MesoRecorder meso(prm);
  meso.check_increment(prm, rate * sim.dt);
  if (opt.check_only) return 0; // every input is valid; nothing was written
  run.open();
  meso.open(run.dir(), run.resumed(), run.resumed_checkpoint());
  run.add_checkpoint_state([&meso](io::H5File& f) { meso.save_state(f); });
  run.before_checkpoint([&meso] { meso.settle(); });
  run.start_preparation(spec);
  scene.emplace("dmean", mean_diameter(sim.grains)); // final after the radius growth
  auto start_test = [&] {
    scene["dmean"] = mean_diameter(sim.grains);
    scene["phase"] = 1;
    scene["H0"] = sim.extent(1);
    scene["W0"] = sim.extent(0);
    sim.law.friction = test_friction;
    sim.local_damping = test_damping;
    for (auto& w : sim.walls) {
      w.control = dem::WallControl::kStress;
      w.target_stress = p0;
      w.max_speed = vmax;
      w.servo_gain = gain;
    }
    dem::start_axial_compression(sim, rate);
    sim.update_timestep();
    sim.reset_energy(); // the balance is reported over the test (thesis Fig. 4.5)
    run.snapshot();
  };
  bool loaded = false;
  if (!run.resumed()) {
    if ((loaded = run.load_sample())) {
      sim.initialize(1.0);
      start_test();
    } else {
      run.snapshot();
    }
  }

  auto step = [&]() -> bool {
    if (scene["phase"] == 0) {
      if (run.advance_preparation()) start_test();
      if (sim.step % ts_every == 0)
        run.row(row_of(sim, 0, {sim.extent(0), sim.extent(1)}, scene["dmean"], density));
      return true;
    }
    const Reference ref{scene["W0"], scene["H0"]};
    if (std::log(ref.height / sim.extent(1)) >= final_strain) return false;
    sim.advance((sim.step + 1) % ts_every == 0);
    if (sim.step % ts_every == 0) run.row(row_of(sim, 1, ref, scene["dmean"], density));
    meso.after_step(sim, std::log(ref.height / sim.extent(1)), rate * sim.dt);
    return true;
  };
  auto fraction = [&] {
    return scene["phase"] == 0 ? 0.0 : std::log(scene["H0"] / sim.extent(1)) / final_strain;
  };
  auto phase = [&]() -> std::string {
    return scene["phase"] == 0 ? dem::phase_name(run.preparation().phase) : "biaxial";
  };
  const int rc = run.loop(step, fraction, phase);
  if (rc != 0) return rc;

  // Read back, so that a resumed run's summary covers the whole test (phase 1).
  const io::CsvTable rows = io::CsvTable(run.file("timeseries.csv")).where("phase", 1);
  if (rows.empty()) throw NumericalError("the test wrote no row (timeseries interval too large?)");
  nlohmann::json summary = summarise(rows, critical_from);
  summary["scene"] = "biaxial";
  describe_validity(summary, run);
  summary["grains"] = sim.grains.size();
  summary["mean_radius"] = 0.5 * mean_diameter(sim.grains);
  summary["steps"] = sim.step;
  summary["wall_seconds"] =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  summary["prepared_porosity"] = rows.at(0, "porosity"); // the first test row: the prepared state
  summary["prepared_coordination"] = rows.at(0, "coordination");
  meso.finish(sim);
  if (meso.enabled()) {
    summary["meso_snapshots"] = meso.snapshots();
    summary["bursts"] = meso.bursts();
    summary["meso"] = meso.summary();
  }
  io::write_atomically(run.file("summary.json"), summary.dump(2) + "\n");
  std::fprintf(
      stderr,
      "q/p peak %.3f at axial strain %.4f, at 10%% %.3f, critical %.3f; contraction max "
      "%.4f, final volumetric strain %.4f; |residual|/plastic max %.2e\n",
      summary["peak_stress_ratio"].get<double>(), summary["axial_strain_at_peak"].get<double>(),
      summary["stress_ratio_at_10pct"].is_null() ? NAN
                                                 : summary["stress_ratio_at_10pct"].get<double>(),
      summary["critical_stress_ratio"].get<double>(), summary["max_contraction"].get<double>(),
      summary["final_volumetric_strain"].get<double>(),
      summary["max_residual_over_plastic"].get<double>());

  run.complete(biaxial_plots(loaded));
  return 0;
}

} // namespace mesogran::app
