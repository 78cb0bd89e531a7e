#include "apps/scenes/slope.hpp"

#include <deal.II/base/mpi.h>

#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <memory>
#include <type_traits>

#include "apps/mpi_session.hpp"
#include "apps/plots.hpp"
#include "apps/scenes/continuum_run.hpp"
#include "base/error.hpp"
#include "dem/io/output.hpp"
#include "fem/collapse.hpp"
#include "fem/constitutive.hpp"
#include "fem/geometry.hpp"
#include "fem/mohr_coulomb.hpp"
#include "fem/solid.hpp"

namespace mesogran::app {

using dealii::Patterns::Bool;
using dealii::Patterns::Double;
using dealii::Patterns::Integer;
using dealii::Patterns::Selection;

void declare_slope(dealii::ParameterHandler& ph) {
  ph.declare_entry("Scene", "slope", Selection("slope"), "Scene type; mandatory in a scene file",
                   true);
  ph.enter_subsection("Geometry");
  ph.declare_entry("Type", "slope", Selection("slope|layer"),
                   "slope: a finite slope; layer: a layer periodic in x (an infinite slope when "
                   "the gravity vector is turned), Height deep and Layer width wide");
  ph.declare_entry("Height", "10", Double(0),
                   "Height of the crest above the toe, or depth of the layer [m]");
  ph.declare_entry("Layer width", "2", Double(0), "layer: period along x [m]");
  declare_slope_shape(ph, {"26.57", "10", "4"});
  ph.declare_entry("Degree", "2", Integer(1, 4), "Polynomial degree of the elements [-]");
  ph.declare_entry("Kinematics", "small-strain", Selection("small-strain|updated-lagrangian"),
                   "small-strain: strain and equilibrium on the reference mesh; "
                   "updated-lagrangian: each step's strain measured on the configuration moved "
                   "by the committed displacement, equilibrium on the moved one, the stress "
                   "turned by the spin (Hughes & Winget; docs/fem.md, Solver)");
  ph.leave_subsection();

  ph.enter_subsection("Boundary");
  ph.declare_entry("Left", "roller", Selection("free|roller|fixed"),
                   "x = 0 side of a slope: free, roller (no normal displacement) or fixed; a "
                   "layer is periodic across its sides and ignores Left and Right");
  ph.declare_entry("Right", "roller", Selection("free|roller|fixed"),
                   "Far side of a slope with a foundation (a slope on a rigid base has none)");
  ph.declare_entry("Bottom", "fixed", Selection("free|roller|fixed"), "Base of the model");
  ph.leave_subsection();

  ph.enter_subsection("Material");
  ph.declare_entry("Law", "drucker-prager", Selection("elastic|drucker-prager|mohr-coulomb"),
                   "elastic: linear isotropic; drucker-prager: perfectly plastic, matched to "
                   "Mohr-Coulomb in plane strain (exact for associated flow only); "
                   "mohr-coulomb: perfectly plastic, non-associated");
  ph.declare_entry("Young modulus", "1e8", Double(0), "E of the continuum [Pa]");
  ph.declare_alias("Young modulus", "Young's modulus", true); // the name of earlier releases
  ph.declare_entry("Poisson's ratio", "0.3", Double(-1, 0.5), "nu [-], below 0.5");
  ph.declare_entry("Density", "2039", Double(0),
                   "[kg/m^3]; 2039 gives a unit weight of 20 kN/m^3 under 9.81 m/s^2");
  ph.declare_entry("Cohesion", "10e3", Double(0),
                   "c of Mohr-Coulomb [Pa] (10 kPa: c / (gamma H) = 0.05 for the default slope)");
  ph.declare_entry("Friction angle", "20", Double(0, 89.9), "phi of Mohr-Coulomb [deg]");
  ph.declare_entry("Dilatancy angle", "0", Double(0, 89.9),
                   "psi [deg], at most the friction angle (psi = phi: associated flow)");
  ph.declare_entry("Softening modulus", "0", Double(0),
                   "drucker-prager: H of the linear cohesion softening c(kappa) = max(c_r, c - H "
                   "kappa), kappa the equivalent plastic shear strain; 0: perfectly plastic [Pa]");
  ph.declare_entry("Residual cohesion", "0", Double(0),
                   "drucker-prager with softening: c_r, at most Cohesion [Pa]");
  ph.leave_subsection();

  ph.enter_subsection("Loading");
  ph.declare_entry(
      "Type", "gravity-increase", Selection("gravity-increase|gravity-rotation|strength-reduction"),
      "gravity-increase: gravity times a factor; gravity-rotation: the gravity vector turned "
      "towards the toe by an angle (the DEM tilt test); strength-reduction: full gravity, c "
      "and tan(phi) divided by a factor (psi too when it is nonzero)");
  ph.declare_entry("Gravity", "9.81", Double(0), "Magnitude of gravity [m/s^2]");
  declare_load_steps(ph, {"0.5", "0.1", "1e-3", "0.5", "5", "4"});
  ph.declare_entry("Control", "load", Selection("load|arc-length"),
                   "gravity-increase and gravity-rotation: load (each step raises the load by "
                   "Step) or arc-length (after the first step, at Start, each step is "
                   "Displacement step long and the gravity factor or angle is the unknown: the "
                   "run follows the slope through its peak and past it, to a stop below)");
  declare_path_control(ph, "arc-length: the root-mean-square nodal displacement of a step [m]");
  ph.declare_entry("Collapse rate", "10", Double(0),
                   "When Newton fails below Min step, the last converged factor is a factor of "
                   "safety (strength-reduction) or a failure load (gravity-increase, "
                   "gravity-rotation) only if the control displacement's rate over the last "
                   "converged increment reached this (a mechanism); else Newton stalled and "
                   "the limit is not determined. The rate is F (du/dF) / u(first step) for "
                   "strength-reduction, F (du/dF) / u = d ln u / d ln F (1 when elastic) for "
                   "the gravity loadings [-]");
  ph.leave_subsection();

  declare_solver(ph, {"1e-9", "25", "true"});

  ph.enter_subsection("Output");
  ph.declare_entry("Plots", "true", Bool(), "PNG plots of timeseries.csv (gnuplot)");
  ph.declare_entry("Field interval", "5", Integer(0),
                   "VTU fields every this many converged steps, and the last one; "
                   "0: only the last [-]");
  ph.declare_entry("Checkpoint interval", "0", Integer(0),
                   "Converged steps between checkpoints (0: at the end and on SIGINT only); "
                   "--resume continues from the last one [-]");
  ph.declare_entry("Control point x", "-1", Double(),
                   "Control point of the displacement columns [m]; negative: the crest edge");
  ph.declare_entry("Control point y", "-1", Double(), "[m]; negative: the crest height");
  ph.leave_subsection();
}

namespace {

struct Material {
  std::string law;
  double young, poisson, density, cohesion, friction, dilatancy, softening, residual;
};

Material read_material(const SceneParameters& prm) {
  const Material m{prm.get("Material/Law"),
                   prm.positive("Material/Young modulus"),
                   prm.get_double("Material/Poisson's ratio"),
                   prm.positive("Material/Density"),
                   prm.get_double("Material/Cohesion"),
                   prm.get_double("Material/Friction angle"),
                   prm.get_double("Material/Dilatancy angle"),
                   prm.get_double("Material/Softening modulus"),
                   prm.get_double("Material/Residual cohesion")};
  if (m.softening > 0 && m.law != "drucker-prager")
    throw prm.invalid("Material/Softening modulus", "cohesion softening is Drucker-Prager's");
  if (m.softening > 0 && m.residual > m.cohesion)
    throw prm.invalid("Material/Residual cohesion", "must not exceed Cohesion");
  if (m.law != "elastic") {
    if (m.dilatancy > m.friction)
      throw prm.invalid("Material/Dilatancy angle", "must not exceed the friction angle");
    if (m.cohesion == 0 && m.friction == 0)
      throw prm.invalid("Material/Cohesion", "cohesion and friction angle are both zero");
  }
  return m;
}

// The law at strength reduction factor F (F = 1: the material itself).
std::unique_ptr<fem::ConstitutiveLaw> make_law(const Material& m, double F) {
  if (m.law == "elastic") return std::make_unique<fem::LinearElastic>(m.young, m.poisson);
  const auto reduce = [F](double deg) {
    return std::atan(std::tan(deg * M_PI / 180.0) / F) * 180.0 / M_PI;
  };
  const fem::DruckerPragerParameters p{
      m.young,     m.poisson,     m.cohesion / F, reduce(m.friction), reduce(m.dilatancy),
      m.softening, m.residual / F};
  if (m.law == "mohr-coulomb") return std::make_unique<fem::MohrCoulomb>(p);
  return std::make_unique<fem::DruckerPrager>(p);
}

struct SlopeGeometryInput {
  fem::SlopeGeometry geo;
  bool layer = false;
};

SlopeGeometryInput read_slope_geometry(const SceneParameters& prm) {
  SlopeGeometryInput in;
  in.layer = prm.get("Geometry/Type") == "layer";
  in.geo = read_slope_shape(prm);
  return in;
}

// The slope or layer mesh; returns the control point of the displacement columns.
dealii::Point<2> make_slope_mesh(const SceneParameters& prm, const SlopeGeometryInput& in,
                                 fem::Triangulation& tria) {
  dealii::Point<2> control(prm.get_double("Output/Control point x"),
                           prm.get_double("Output/Control point y"));
  if (control[0] < 0) control[0] = in.geo.crest_width;
  if (control[1] < 0) control[1] = in.geo.height;
  try {
    if (in.layer) {
      const double width = prm.positive("Geometry/Layer width");
      const auto nx = static_cast<unsigned>(
          std::max(2L, std::lround(width / in.geo.height * in.geo.cells_per_height)));
      fem::make_layer(tria, width, in.geo.height, nx, in.geo.cells_per_height);
      if (prm.get_double("Output/Control point x") < 0) control[0] = 0.5 * width;
    } else {
      fem::make_slope(tria, in.geo);
    }
  } catch (const InputError& e) {
    throw prm.invalid(in.layer ? "Geometry/Layer width" : "Geometry/Height", e.what());
  }
  return control;
}

// From the Boundary section; a layer is periodic across its sides.
std::vector<fem::DisplacementBC> slope_boundaries(const SceneParameters& prm, bool layer) {
  std::vector<fem::DisplacementBC> bcs;
  const auto boundary = [&](const char* key, unsigned id, bool normal_is_x) {
    const std::string kind = prm.get(std::string("Boundary/") + key);
    if (kind == "fixed") bcs.push_back({id, true, true, {}, {}});
    if (kind == "roller") bcs.push_back({id, normal_is_x, !normal_is_x, {}, {}});
  };
  boundary("Bottom", fem::kBottom, false);
  if (!layer) {
    boundary("Left", fem::kLeft, true);
    boundary("Right", fem::kRight, true);
  }
  if (prm.get("Boundary/Bottom") == "free" && (layer || prm.get("Boundary/Left") == "free"))
    throw prm.invalid("Boundary/Bottom",
                      "the model would be free to move as a rigid body: fix or roller the base");
  return bcs;
}

void draw_slope_plots(const ContinuumRun& run, const std::vector<std::string>& columns,
                      const std::string& loading) {
  const std::string unit = loading == "gravity-rotation"     ? "angle [deg]"
                           : loading == "strength-reduction" ? "strength reduction factor [-]"
                                                             : "gravity factor [-]";
  draw_plots(run.dir(), run.file("timeseries.csv"), columns,
             {{"control_displacement.png",
               "Control point displacement",
               "load",
               {"ux_control", "uy_control"},
               unit,
               "displacement [m]"},
              {"second_order_work.png",
               "Area with W2 <= 0 and plastic area",
               "load",
               {"W2_negative_area_fraction", "plastic_area_fraction"},
               unit,
               "area fraction [-]"},
              {"newton.png",
               "Newton iterations per step",
               "load",
               {"iterations"},
               unit,
               "iterations [-]"}});
}

const std::vector<std::string> kSlopeColumns{"step",
                                             "load",
                                             "iterations",
                                             "line_searches",
                                             "residual",
                                             "ux_control",
                                             "uy_control",
                                             "W2_mean",
                                             "W2_negative_area_fraction",
                                             "W2_points_negative",
                                             "W2_min_normalised",
                                             "W2_min_x",
                                             "W2_min_y",
                                             "plastic_area_fraction",
                                             "cuts"};

// The timeseries row of committed step steps at loading level.
io::Row slope_row(long steps, double level, const fem::StepReport& r, const fem::Vec2& u,
                  const fem::SecondOrderWork& w, long cuts) {
  io::Row row(kSlopeColumns);
  row["step"] = double(steps);
  row["load"] = level;
  row["iterations"] = double(r.iterations);
  row["line_searches"] = double(r.line_searches);
  row["residual"] = r.residual;
  row["ux_control"] = u[0];
  row["uy_control"] = u[1];
  row["W2_mean"] = w.mean;
  row["W2_negative_area_fraction"] = w.area_fraction_negative;
  row["W2_points_negative"] = double(w.points_negative);
  row["W2_min_normalised"] = w.min_normalised;
  row["W2_min_x"] = w.where_min[0];
  row["W2_min_y"] = w.where_min[1];
  row["plastic_area_fraction"] = w.plastic_area_fraction;
  row["cuts"] = double(cuts);
  return row;
}

// The verdict on a run's limit: "limit point" (arc length: the load peaked and fell, its peak
// is the failure load), "mechanism" (the last converged factor is the factor of safety or the
// failure load: the displacement grew without bound at it), "newton stall" (it is not), or
// "not reached" (the run ended at Loading/End).
std::string collapse_verdict(const fem::LoadStepper& stepper, const fem::CollapseDetector& c) {
  const bool path = stepper.settings().displacement_control;
  if (path && stepper.past_limit_point()) return "limit point";
  if (path && c.mechanism()) return "mechanism"; // a plateau: the load held, the crest moving on
  if (!stepper.limit_reached()) return "not reached";
  return c.mechanism() ? "mechanism" : "newton stall";
}

// The verdict's part of slope_summary.json (fem/collapse.hpp): the factor of safety of a
// strength reduction, the failure load of a gravity loading, each only for a mechanism.
void add_collapse(nlohmann::json& j, const fem::LoadStepper& stepper,
                  const fem::CollapseDetector& c, bool reduction) {
  const std::string verdict = collapse_verdict(stepper, c);
  const auto number = [](double v) { return std::isnan(v) ? nlohmann::json() : nlohmann::json(v); };
  j["collapse"] = verdict;
  j[reduction ? "factor_of_safety" : "failure_load"] =
      verdict == "limit point" ? nlohmann::json(stepper.state().peak)
      : verdict == "mechanism" ? nlohmann::json(stepper.converged_level())
                               : nlohmann::json();
  if (stepper.settings().displacement_control && stepper.state().has_peak) {
    // Arc length: the largest load along the path, the control point's displacement there and
    // at the end (its multiple of the peak's: how far past the peak the run went).
    j["peak_load"] = stepper.state().peak;
    j["control_displacement_at_peak"] = stepper.state().peak_displacement;
    j["control_displacement_at_end"] = c.last_displacement();
    const long from = stepper.state().control_point_from;
    j["control_point_from_step"] = from > 0 ? nlohmann::json(from) : nlohmann::json();
  }
  j["displacement_rate"] = number(c.rate());
  j["displacement_rate_kind"] = c.scale_free() ? "F du/dF / u" : "F du/dF / u(first step)";
  j["displacement_rate_threshold"] = c.threshold();
  j["displacement_growth"] = number(c.growth());
  j["mechanism_first_at"] = number(c.first_mechanism_level());
  j["displacement_rate_largest"] = number(c.largest_rate());
  j["displacement_rate_largest_at"] = number(c.largest_rate_level());
  // Under a constant load, int dsigma : deps = (external work increment) = 0: the mean W2 is
  // zero by equilibrium, so some area must have W2 <= 0 whatever the stability.
  if (reduction)
    j["W2_criterion"] = "not applicable: the load is constant, so the mean W2 is zero by "
                        "equilibrium and some area has W2 <= 0 at every step";
}

// slope_summary.json: the last converged load, why the run stopped, where W2 first reached
// zero (level NaN: never), the verdict on the limit and the run's size and time.
void write_slope_summary(const ContinuumRun& run, const fem::LoadStepper& stepper,
                         const std::string& loading, double first_negative_level,
                         const dealii::Point<2>& first_negative_point,
                         const fem::CollapseDetector& collapse, std::size_t dofs, std::size_t cells,
                         unsigned ranks, double seconds) {
  const bool any = stepper.any_converged();
  const double converged_level = any ? stepper.converged_level() : std::nan("");
  const bool limit = stepper.limit_reached();
  nlohmann::json j;
  j["loading"] = loading;
  j["load_unit"] = loading == "gravity-rotation" ? "deg" : "-";
  j["last_converged_load"] = any ? nlohmann::json(converged_level) : nlohmann::json();
  j["limit_reached"] = limit;
  j["why"] = stepper.why();
  j["steps"] = stepper.state().steps;
  j["cuts"] = stepper.state().cuts;
  j["first_W2_nonpositive_load"] =
      !std::isnan(first_negative_level) ? nlohmann::json(first_negative_level) : nlohmann::json();
  j["first_W2_nonpositive_point"] =
      !std::isnan(first_negative_level)
          ? nlohmann::json({first_negative_point[0], first_negative_point[1]})
          : nlohmann::json();
  add_collapse(j, stepper, collapse, loading == "strength-reduction");
  j["dofs"] = dofs;
  j["cells"] = cells;
  j["ranks"] = ranks;
  j["seconds"] = seconds;
  describe_build(j);
  io::write_atomically(run.file("slope_summary.json"), j.dump(2) + "\n");
}

} // namespace

fem::Vec2 gravity_of_loading(const std::string& loading, double gravity, double level) {
  fem::Vec2 g;
  if (loading == "gravity-increase") {
    g[1] = -gravity * level;
  } else if (loading == "gravity-rotation") { // towards the toe (+x)
    g[0] = gravity * std::sin(level * M_PI / 180.0);
    g[1] = -gravity * std::cos(level * M_PI / 180.0);
  } else {
    g[1] = -gravity;
  }
  return g;
}

int run_slope(const SceneParameters& prm, const RunOptions& options) {
  const MpiSession mpi; // the continuum code needs MPI and PETSc
  const MPI_Comm comm = MPI_COMM_WORLD;
  const bool root = dealii::Utilities::MPI::this_mpi_process(comm) == 0;
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<std::string>& columns = kSlopeColumns;
  // The folder is checked first; a resumed run reads its progress record here.
  ContinuumRun run(prm, options, comm, columns);

  // ---- Input, all checked before anything runs.
  const SlopeGeometryInput in = read_slope_geometry(prm);
  const Material mat = read_material(prm);
  const std::string loading = prm.get("Loading/Type");
  const double gravity = prm.get_double("Loading/Gravity");
  fem::LoadStepSettings steps_in = read_load_steps(prm);
  steps_in.displacement_control = prm.get("Loading/Control") == "arc-length";
  if (steps_in.displacement_control && loading == "strength-reduction")
    throw prm.invalid("Loading/Control", "arc-length control follows a body load (gravity "
                                         "increase or rotation); a strength reduction changes "
                                         "the law, not a load");
  read_path_control(prm, steps_in);
  if (steps_in.control_point_past_limit && !steps_in.displacement_control)
    throw prm.invalid("Loading/Past peak control",
                      "displacement past the limit point follows an arc-length path "
                      "(Loading/Control = arc-length)");
  if (loading == "strength-reduction" && !(steps_in.start > 0))
    throw prm.invalid("Loading/Start", "a strength reduction factor must be positive");
  if (loading == "gravity-rotation" && !(steps_in.start >= 0 && steps_in.end < 90))
    throw prm.invalid("Loading/End", "gravity angles must lie in [0, 90) degrees");
  fem::LoadStepper stepper(steps_in);
  const bool reduction = loading == "strength-reduction";
  fem::CollapseDetector collapse(prm.positive("Loading/Collapse rate"), !reduction);
  const fem::NewtonSettings newton = read_newton(prm);
  refuse_stabilisation(prm, newton);
  const long field_interval = prm.get_integer("Output/Field interval");
  const long checkpoint_interval = prm.get_integer("Output/Checkpoint interval");

  // ---- Mesh, law, boundary conditions, solver.
  fem::Triangulation tria(comm);
  dealii::Point<2> control = make_slope_mesh(prm, in, tria);
  const double first_level = run.resumed() ? run.saved_state().converged : steps_in.start;
  std::unique_ptr<fem::ConstitutiveLaw> law =
      make_law(mat, loading == "strength-reduction" ? first_level : 1.0);
  const std::vector<fem::DisplacementBC> bcs = slope_boundaries(prm, in.layer);
  fem::QuasiStaticSolid solid(tria, *law, mat.density,
                              static_cast<unsigned>(prm.get_integer("Geometry/Degree")), bcs,
                              newton, in.layer);
  if (options.check_only) return 0; // every input is valid; nothing was written

  // ---- A continued run: the solver's committed state and the stepper's progress.
  double first_negative_level = std::nan(""); // NaN until some point has W2 <= 0
  dealii::Point<2> first_negative_point;
  if (run.resumed()) {
    stepper.resume(run.saved_state());
    solid.load(run.saved_pieces("solid", "bin"));
    const nlohmann::json& s = run.saved_scene();
    if (s.contains("first_W2_nonpositive_load")) {
      first_negative_level = s["first_W2_nonpositive_load"].get<double>();
      first_negative_point = {s["first_W2_nonpositive_point"].at(0).get<double>(),
                              s["first_W2_nonpositive_point"].at(1).get<double>()};
    }
    fem::CollapseDetector::each(collapse, [&](const char* k, auto& v) {
      // NaN is written as null; a checkpoint of an earlier version lacks the later fields.
      if (s.contains(k) && !s[k].is_null()) v = s[k].get<std::remove_reference_t<decltype(v)>>();
    });
  }
  solid.set_updated_lagrangian(prm.get("Geometry/Kinematics") ==
                               "updated-lagrangian"); // after load
  run.open(stepper.state().steps);
  const auto gravity_at = [&](double level) { return gravity_of_loading(loading, gravity, level); };
  const auto write_fields = [&](double at) {
    const std::string f = solid.write_vtu(run.dir() + "/fields", "slope",
                                          static_cast<unsigned>(stepper.state().steps));
    run.add_field("slope.pvd", at, "fields/" + f);
  };
  const auto write_checkpoint = [&] {
    solid.save(run.piece("solid", dealii::Utilities::MPI::this_mpi_process(comm), "bin"));
    nlohmann::json s = nlohmann::json::object();
    if (!std::isnan(first_negative_level)) {
      s["first_W2_nonpositive_load"] = first_negative_level;
      s["first_W2_nonpositive_point"] = {first_negative_point[0], first_negative_point[1]};
    }
    fem::CollapseDetector::each(collapse, [&](const char* k, const auto& v) { s[k] = v; });
    run.checkpoint(stepper.state(), s);
  };

  // ---- Load steps: solve, cut or commit, record.
  bool fields_current = false;
  while (true) {
    if (run.stop_requested()) {
      if (stepper.any_converged()) write_checkpoint();
      run.finish("interrupted (checkpoint written)");
      return 3;
    }
    // Arc length after the first step: the load is an unknown, from the last converged one;
    // past the limit point, with Past peak control = displacement, the control point's advance
    // is prescribed instead.
    const bool by_path = stepper.by_displacement();
    double level = by_path ? stepper.converged_level() : stepper.level();
    if (loading == "strength-reduction") {
      law = make_law(mat, level);
      solid.set_law(*law);
    }
    const fem::StepReport r =
        stepper.by_control_point()
            ? solid.solve(gravity_at, level, advance_control_point(solid, control, stepper))
        : by_path ? solid.solve(gravity_at, level,
                                fem::LoadArcLengthControl{stepper.displacement_step(),
                                                          stepper.last_increment()})
                  : solid.solve(gravity_at(level));
    if (!r.converged) { // cut the step and retry from the last converged level
      if (!stepper.failed(r.failure)) break;
      continue;
    }
    const fem::SecondOrderWork w = solid.commit();
    const fem::Vec2 u = solid.displacement_near(control);
    collapse.add(level, u.norm());
    if (w.points_negative > 0 && std::isnan(first_negative_level)) {
      first_negative_level = level;
      first_negative_point = w.where_min;
    }
    const bool more =
        stepper.converged(level, r.iterations, r.line_searches, u.norm(), {{u[0], u[1]}});
    const long steps = stepper.state().steps;
    run.row(slope_row(steps, level, r, u, w, stepper.last_cuts()));
    if (root && options.progress)
      std::fprintf(stderr, "\rstep %ld  load %.5g  Newton %u  plastic %.3f  W2<=0 %.3f   ", steps,
                   level, r.iterations, w.plastic_area_fraction, w.area_fraction_negative);
    fields_current = field_interval > 0 && steps % field_interval == 0;
    if (fields_current) write_fields(level);
    if (checkpoint_interval > 0 && steps % checkpoint_interval == 0) write_checkpoint();
    if (!more) break;
  }
  const bool any = stepper.any_converged();
  if (any) {
    if (!fields_current) write_fields(stepper.converged_level());
    write_checkpoint();
  }
  if (root && options.progress) std::fprintf(stderr, "\n");

  // ---- Summary and plots.
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double converged_level = any ? stepper.converged_level() : std::nan("");
  const bool limit = stepper.limit_reached();
  if (root) {
    write_slope_summary(run, stepper, loading, first_negative_level, first_negative_point, collapse,
                        solid.n_dofs(), tria.n_global_active_cells(),
                        dealii::Utilities::MPI::n_mpi_processes(comm), seconds);
    if (prm.get_bool("Output/Plots")) draw_slope_plots(run, columns, loading);
    std::printf("slope: %s, last converged load %.6g after %ld steps (%ld cuts)%s; W2 <= 0 "
                "first at %s; %u dofs, %.1f s\n",
                loading.c_str(), converged_level, stepper.state().steps, stepper.state().cuts,
                limit ? ", limit reached" : "",
                !std::isnan(first_negative_level) ? std::to_string(first_negative_level).c_str()
                                                  : "never",
                static_cast<unsigned>(solid.n_dofs()), seconds);
    const std::string verdict = collapse_verdict(stepper, collapse);
    const char* what = reduction ? "factor of safety" : "failure load";
    const char* rate = reduction ? "F du/dF / u1" : "F du/dF / u";
    const fem::LoadStepState& st = stepper.state();
    if (verdict == "limit point")
      std::printf("%s %.6g: a limit point passed (the load fell to %.6g, %.1f %% below it; the "
                  "control point moved %.4g m there, %.4g m at the end)\n",
                  what, st.peak, converged_level, 100 * (1 - converged_level / st.peak),
                  st.peak_displacement, collapse.last_displacement());
    if (verdict == "mechanism")
      std::printf("%s %.6g: a mechanism (displacement rate %s = %.3g, threshold %.3g)\n", what,
                  converged_level, rate, collapse.rate(), collapse.threshold());
    if (verdict == "newton stall")
      std::fprintf(stderr,
                   "warning: Newton stalled at F = %.6g without a mechanism (displacement rate "
                   "%s = %.3g, below Loading/Collapse rate = %.3g; displacement %.3g x "
                   "the first step's): the %s is not determined\n",
                   converged_level, rate, collapse.rate(), collapse.threshold(), collapse.growth(),
                   what);
    if (verdict != "mechanism" && !std::isnan(collapse.first_mechanism_level()))
      std::fprintf(stderr,
                   "warning: the displacement rate reached the threshold earlier, at F = %.6g "
                   "(largest %.3g at F = %.6g), and fell again: a mechanism that stiffened (under "
                   "finite strain, its changing geometry; docs/fem.md)\n",
                   collapse.first_mechanism_level(), collapse.largest_rate(),
                   collapse.largest_rate_level());
  }
  if (!any) {
    run.finish("failed: no converged step");
    return 4;
  }
  // Under load control Newton failing below Min step is how the limit is found; a followed
  // path that is lost there did not go where it was asked to (--resume may go on, with other
  // Solver settings).
  if (limit && steps_in.displacement_control) {
    run.finish("stopped at the limit: Newton failed below the minimum step after load " +
               std::to_string(converged_level) + ", before the path's end");
    return kExitStoppedAtLimit;
  }
  run.finish("completed");
  return 0;
}

} // namespace mesogran::app
