#include "apps/scenes/slope.hpp"

#include <deal.II/base/data_out_base.h>
#include <deal.II/base/mpi.h>

#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

#include "apps/mpi_session.hpp"
#include "apps/plots.hpp"
#include "apps/run_directory.hpp"
#include "dem/error.hpp"
#include "dem/io/output.hpp"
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
  ph.declare_entry("Angle", "26.57", Double(0, 90),
                   "Angle of the slope face to the horizontal [deg] (26.57: a 2:1 slope)");
  ph.declare_entry("Crest width", "10", Double(0), "Flat ground behind the crest [m]");
  ph.declare_entry("Toe width", "0", Double(0),
                   "Flat ground in front of the toe [m]; needs a foundation");
  ph.declare_entry("Foundation depth", "0", Double(0),
                   "Soil below the toe level [m]; 0: the slope stands on a rigid base");
  ph.declare_entry("Cells per height", "4", Integer(1, 1000),
                   "Elements over the slope height (the mesh size is Height / this) [-]");
  ph.declare_entry("Degree", "2", Integer(1, 4), "Polynomial degree of the elements [-]");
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
  ph.declare_entry("Young's modulus", "1e8", Double(0), "E [Pa]");
  ph.declare_entry("Poisson's ratio", "0.3", Double(-1, 0.5), "nu [-], below 0.5");
  ph.declare_entry("Density", "2039", Double(0),
                   "[kg/m^3]; 2039 gives a unit weight of 20 kN/m^3 under 9.81 m/s^2");
  ph.declare_entry("Cohesion", "10e3", Double(0),
                   "c of Mohr-Coulomb [Pa] (10 kPa: c / (gamma H) = 0.05 for the default slope)");
  ph.declare_entry("Friction angle", "20", Double(0, 89.9), "phi of Mohr-Coulomb [deg]");
  ph.declare_entry("Dilatancy angle", "0", Double(0, 89.9),
                   "psi [deg], at most the friction angle (psi = phi: associated flow)");
  ph.leave_subsection();

  ph.enter_subsection("Loading");
  ph.declare_entry(
      "Type", "gravity-increase", Selection("gravity-increase|gravity-rotation|strength-reduction"),
      "gravity-increase: gravity times a factor; gravity-rotation: the gravity vector turned "
      "towards the toe by an angle (the DEM tilt test); strength-reduction: full gravity, c "
      "and tan(phi) divided by a factor (psi too when it is nonzero)");
  ph.declare_entry("Gravity", "9.81", Double(0), "Magnitude of gravity [m/s^2]");
  ph.declare_entry("Start", "0.5", Double(),
                   "First load level: gravity factor [-], angle [deg] or strength "
                   "reduction factor [-]; reached in one step from the unloaded state");
  ph.declare_entry("Step", "0.1", Double(0), "First load increment after Start [load unit]");
  ph.declare_entry("Min step", "1e-3", Double(0),
                   "The run ends (limit reached) when a failed step would be cut below this");
  ph.declare_entry("Max step", "0.5", Double(0), "Largest load increment [load unit]");
  ph.declare_entry("End", "5", Double(), "Last load level [load unit]");
  ph.declare_entry("Growth", "1.5", Double(1),
                   "Step growth after a step that converged in at most Easy iterations [-]");
  ph.declare_entry("Easy iterations", "4", Integer(1), "See Growth [-]");
  ph.leave_subsection();

  ph.enter_subsection("Solver");
  ph.declare_entry("Tolerance", "1e-9", Double(0),
                   "Newton: residual norm over the norm of the forces [-]");
  ph.declare_entry("Max iterations", "25", Integer(1), "Newton iterations per step [-]");
  ph.declare_entry("Line search", "true", Bool(), "Backtracking on the residual norm");
  ph.declare_entry("Linear solver", "mumps", Selection("mumps|gmres-amg"),
                   "mumps: direct (robust near the limit load); gmres-amg: iterative, for "
                   "large meshes");
  ph.leave_subsection();

  ph.enter_subsection("Output");
  ph.declare_entry("Plots", "true", Bool(), "PNG plots of timeseries.csv (gnuplot)");
  ph.declare_entry("Field interval", "5", Integer(0),
                   "VTU fields every this many converged steps, and the last one; "
                   "0: only the last [-]");
  ph.declare_entry("Control point x", "-1", Double(),
                   "Control point of the displacement columns [m]; negative: the crest edge");
  ph.declare_entry("Control point y", "-1", Double(), "[m]; negative: the crest height");
  ph.leave_subsection();
}

namespace {

struct Material {
  std::string law;
  double young, poisson, density, cohesion, friction, dilatancy;
};

// The law at strength reduction factor F (F = 1: the material itself).
std::unique_ptr<fem::ConstitutiveLaw> make_law(const Material& m, double F) {
  if (m.law == "elastic") return std::make_unique<fem::LinearElastic>(m.young, m.poisson);
  const auto reduce = [F](double deg) {
    return std::atan(std::tan(deg * M_PI / 180.0) / F) * 180.0 / M_PI;
  };
  const fem::DruckerPragerParameters p{m.young, m.poisson, m.cohesion / F, reduce(m.friction),
                                       reduce(m.dilatancy)};
  if (m.law == "mohr-coulomb") return std::make_unique<fem::MohrCoulomb>(p);
  return std::make_unique<fem::DruckerPrager>(p);
}

} // namespace

void append_on_root(io::TimeSeries* csv, const std::vector<double>& row, MPI_Comm comm) {
  std::exception_ptr failed;
  if (csv) try {
      csv->row(row);
    } catch (const IoError&) {
      failed = std::current_exception();
    }
  if (dealii::Utilities::MPI::max(failed ? 1 : 0, comm)) {
    if (failed) std::rethrow_exception(failed);
    throw IoError("rank 0 could not append a row", "timeseries.csv");
  }
}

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
  if (!options.resume_dir.empty())
    throw InputError("a continuum slope has no checkpoints to resume from (it runs in seconds to "
                     "minutes): start it again with --out",
                     options.resume_dir, 0, "--resume");
  RunDirectory::require(options.out_dir, options.folder_use());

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
  const Material mat{prm.get("Material/Law"),
                     prm.positive("Material/Young's modulus"),
                     prm.get_double("Material/Poisson's ratio"),
                     prm.positive("Material/Density"),
                     prm.get_double("Material/Cohesion"),
                     prm.get_double("Material/Friction angle"),
                     prm.get_double("Material/Dilatancy angle")};
  if (mat.law != "elastic") {
    if (mat.dilatancy > mat.friction)
      throw prm.invalid("Material/Dilatancy angle", "must not exceed the friction angle");
    if (mat.cohesion == 0 && mat.friction == 0)
      throw prm.invalid("Material/Cohesion", "cohesion and friction angle are both zero");
  }
  const std::string loading = prm.get("Loading/Type");
  const double gravity = prm.get_double("Loading/Gravity");
  const double start = prm.get_double("Loading/Start"), end = prm.get_double("Loading/End");
  double step = prm.positive("Loading/Step");
  const double min_step = prm.positive("Loading/Min step");
  const double max_step = prm.positive("Loading/Max step");
  const double growth = prm.get_double("Loading/Growth");
  const long easy = prm.get_integer("Loading/Easy iterations");
  if (loading == "strength-reduction" && !(start > 0))
    throw prm.invalid("Loading/Start", "a strength reduction factor must be positive");
  if (loading == "gravity-rotation" && !(start >= 0 && end < 90))
    throw prm.invalid("Loading/End", "gravity angles must lie in [0, 90) degrees");
  if (!(end > start)) throw prm.invalid("Loading/End", "must exceed Start");
  if (min_step > step) throw prm.invalid("Loading/Min step", "must not exceed Step");
  fem::NewtonSettings newton;
  newton.tolerance = prm.positive("Solver/Tolerance");
  newton.max_iterations = static_cast<unsigned>(prm.get_integer("Solver/Max iterations"));
  newton.line_search = prm.get_bool("Solver/Line search");
  newton.linear_solver = prm.get("Solver/Linear solver");
  const long field_interval = prm.get_integer("Output/Field interval");
  dealii::Point<2> control(prm.get_double("Output/Control point x"),
                           prm.get_double("Output/Control point y"));
  if (control[0] < 0) control[0] = geo.crest_width;
  if (control[1] < 0) control[1] = geo.height;

  const bool layer = prm.get("Geometry/Type") == "layer";
  fem::Triangulation tria(comm);
  try {
    if (layer) {
      const double width = prm.positive("Geometry/Layer width");
      const auto nx = static_cast<unsigned>(
          std::max(2L, std::lround(width / geo.height * geo.cells_per_height)));
      fem::make_layer(tria, width, geo.height, nx, geo.cells_per_height);
      if (prm.get_double("Output/Control point x") < 0) control[0] = 0.5 * width;
    } else {
      fem::make_slope(tria, geo);
    }
  } catch (const std::invalid_argument& e) {
    throw prm.invalid(layer ? "Geometry/Layer width" : "Geometry/Height", e.what());
  }
  std::unique_ptr<fem::ConstitutiveLaw> law =
      make_law(mat, loading == "strength-reduction" ? start : 1.0);
  // From the Boundary section; a layer is periodic across its sides.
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
  fem::QuasiStaticSolid solid(tria, *law, mat.density,
                              static_cast<unsigned>(prm.get_integer("Geometry/Degree")), bcs,
                              newton, layer);

  if (options.check_only) return 0; // every input is valid; nothing was written
  std::unique_ptr<RunDirectory> run;
  std::unique_ptr<io::TimeSeries> csv;
  const std::string dir = options.out_dir;
  const std::vector<std::string> columns{"step",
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
  if (root) {
    run = std::make_unique<RunDirectory>(dir, options.folder_use());
    io::write_atomically(run->file("parameters.prm"), parameters_text(prm, options, 0));
    std::filesystem::create_directories(dir + "/fields");
    csv = std::make_unique<io::TimeSeries>(run->file("timeseries.csv"), columns);
  }
  MPI_Barrier(comm); // the folder exists before any rank writes fields
  const auto gravity_at = [&](double level) { return gravity_of_loading(loading, gravity, level); };

  std::vector<std::pair<double, std::string>> pvd;
  double converged_level = std::nan(""), level = start;
  long steps = 0, cuts = 0, cuts_here = 0;
  bool limit = false;
  double first_negative_level = std::nan(""); // NaN until some point has W2 <= 0
  dealii::Point<2> first_negative_point;
  std::string failure;
  auto write_fields = [&](double at) {
    const std::string f = solid.write_vtu(dir + "/fields", "slope", static_cast<unsigned>(steps));
    if (!root) return;
    pvd.emplace_back(at, "fields/" + f);
    std::ostringstream record; // rewritten whole each time: atomically, never half written
    dealii::DataOutBase::write_pvd_record(record, pvd);
    io::write_atomically(dir + "/slope.pvd", record.str());
  };
  bool fields_current = false;
  while (true) {
    if (loading == "strength-reduction") {
      law = make_law(mat, level);
      solid.set_law(*law);
    }
    const fem::StepReport r = solid.solve(gravity_at(level));
    if (!r.converged) { // cut the step and retry from the last converged level
      ++cuts, ++cuts_here;
      failure = r.failure;
      if (std::isnan(converged_level)) { // even the first level failed: come closer to rest
        if (cuts_here > 10) {
          limit = true;
          break;
        }
        level = start * std::pow(0.5, static_cast<double>(cuts_here));
        continue;
      }
      step *= 0.5;
      if (step < min_step) {
        limit = true;
        break;
      }
      level = converged_level + step;
      continue;
    }
    const fem::SecondOrderWork w = solid.commit();
    ++steps;
    converged_level = level;
    const fem::Vec2 u = solid.displacement_near(control);
    if (w.points_negative > 0 && std::isnan(first_negative_level)) {
      first_negative_level = level;
      first_negative_point = w.where_min;
    }
    append_on_root(csv.get(),
                   {double(steps), level, double(r.iterations), double(r.line_searches), r.residual,
                    u[0], u[1], w.mean, w.area_fraction_negative, double(w.points_negative),
                    w.min_normalised, w.where_min[0], w.where_min[1], w.plastic_area_fraction,
                    double(cuts_here)},
                   comm);
    if (root) {
      if (options.progress)
        std::fprintf(stderr, "\rstep %ld  load %.5g  Newton %u  plastic %.3f  W2<=0 %.3f   ", steps,
                     level, r.iterations, w.plastic_area_fraction, w.area_fraction_negative);
    }
    cuts_here = 0;
    fields_current = false;
    if (field_interval > 0 && steps % field_interval == 0) {
      write_fields(level);
      fields_current = true;
    }
    if (level >= end - 1e-12 * std::fabs(end)) break;
    if (r.iterations <= static_cast<unsigned>(easy) && r.line_searches == 0)
      step = std::min(step * growth, max_step);
    level = std::min(level + step, end);
  }
  if (!std::isnan(converged_level) && !fields_current) write_fields(converged_level);
  if (root && options.progress) std::fprintf(stderr, "\n");

  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (root) {
    csv.reset();
    nlohmann::json j;
    j["loading"] = loading;
    j["load_unit"] = loading == "gravity-rotation" ? "deg" : "-";
    j["last_converged_load"] =
        std::isnan(converged_level) ? nlohmann::json() : nlohmann::json(converged_level);
    j["limit_reached"] = limit;
    j["why"] = limit ? "Newton failed at the smallest step: " + failure : "end of the loading";
    j["steps"] = steps;
    j["cuts"] = cuts;
    j["first_W2_nonpositive_load"] =
        !std::isnan(first_negative_level) ? nlohmann::json(first_negative_level) : nlohmann::json();
    j["first_W2_nonpositive_point"] =
        !std::isnan(first_negative_level)
            ? nlohmann::json({first_negative_point[0], first_negative_point[1]})
            : nlohmann::json();
    j["dofs"] = solid.n_dofs();
    j["cells"] = tria.n_global_active_cells();
    j["ranks"] = dealii::Utilities::MPI::n_mpi_processes(comm);
    j["seconds"] = seconds;
    describe_build(j);
    io::write_atomically(run->file("slope_summary.json"), j.dump(2) + "\n");
    if (prm.get_bool("Output/Plots")) {
      const std::string unit = loading == "gravity-rotation"     ? "angle [deg]"
                               : loading == "strength-reduction" ? "strength reduction factor [-]"
                                                                 : "gravity factor [-]";
      draw_plots(dir, run->file("timeseries.csv"), columns,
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
    std::printf("slope: %s, last converged load %.6g after %ld steps (%ld cuts)%s; W2 <= 0 "
                "first at %s; %u dofs, %.1f s\n",
                loading.c_str(), converged_level, steps, cuts, limit ? ", limit reached" : "",
                !std::isnan(first_negative_level) ? std::to_string(first_negative_level).c_str()
                                                  : "never",
                static_cast<unsigned>(solid.n_dofs()), seconds);
    run->finish(limit && std::isnan(converged_level) ? "failed: no converged step" : "completed");
  }
  return std::isnan(converged_level) ? 4 : 0;
}

} // namespace mesogran::app
