#include "apps/scenes/multiscale.hpp"

#include <deal.II/base/data_out_base.h>
#include <deal.II/base/mpi.h>

#include <nlohmann/json.hpp>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <sstream>
#include <tuple>

#include "apps/mpi_session.hpp"
#include "apps/plots.hpp"
#include "apps/run_directory.hpp"
#include "apps/scenes/meso_detail.hpp"
#include "apps/scenes/multiscale_outputs.hpp"
#include "apps/scenes/slope.hpp"
#include "coupling/rev_law.hpp"
#include "coupling/rev_library.hpp"
#include "dem/error.hpp"
#include "dem/io/output.hpp"
#include "fem/geometry.hpp"
#include "fem/solid.hpp"

namespace mesogran::app {

using dealii::Patterns::Bool;
using dealii::Patterns::Double;
using dealii::Patterns::Integer;
using dealii::Patterns::Selection;

void declare_multiscale(dealii::ParameterHandler& ph) {
  ph.declare_entry("Scene", "multiscale", Selection("multiscale"),
                   "Scene type; mandatory in a scene file");
  ph.enter_subsection("Geometry");
  ph.declare_entry("Type", "biaxial", Selection("biaxial|slope"),
                   "biaxial: Guo & Zhao's sample (axial compression under a confining traction); "
                   "slope: a slope under gravity");
  ph.declare_entry("Width", "0.05", Double(0), "biaxial: sample width [m]");
  ph.declare_entry("Height", "0.1", Double(0), "biaxial: sample height; slope: slope height [m]");
  ph.declare_entry("Cells x", "2", Integer(1, 1000), "biaxial: elements across [-]");
  ph.declare_entry("Cells y", "4", Integer(1, 1000), "biaxial: elements along the height [-]");
  ph.declare_entry("Angle", "45", Double(0, 90), "slope: angle of the face [deg]");
  ph.declare_entry("Crest width", "0.1", Double(0), "slope: flat ground behind the crest [m]");
  ph.declare_entry("Toe width", "0", Double(0),
                   "slope: flat ground in front of the toe (needs a foundation) [m]");
  ph.declare_entry("Foundation depth", "0", Double(0), "slope: layer under the toe [m]");
  ph.declare_entry("Cells per height", "2", Integer(1, 1000), "slope: elements per height [-]");
  ph.declare_entry("Degree", "1", Integer(1, 4),
                   "Polynomial degree of the elements [-]. Q2 with 2 x 2 Gauss points (Guo & "
                   "Zhao's reduced integration) has spurious zero-energy modes: Newton "
                   "corrections then wander in them; Q1 with 2 x 2 is fully integrated");
  ph.declare_entry("Gauss points", "2", Integer(1, 6),
                   "Gauss points per direction: one REV each (Guo & Zhao: 2 x 2) [-]");
  ph.leave_subsection();

  ph.enter_subsection("REV");
  ph.declare_entry("Preset", "guo-zhao", Selection("guo-zhao|thesis|user"),
                   "guo-zhao: the REV of Guo & Zhao's FEMxDEM example (prepareRVE.py); thesis: "
                   "the thesis grains (S2 set); user: the entries below");
  ph.declare_entry("Grains", "400", Integer(20), "Grains per REV [-]");
  ph.declare_entry("Mean radius", "5e-3", Double(0), "user: mean grain radius [m]");
  ph.declare_entry("Size ratio", "2.3333333", Double(1), "user: Dmax / Dmin [-]");
  ph.declare_entry("Density", "2650", Double(0), "user: grain density [kg/m^3]");
  ph.declare_entry("Mass model", "disc", Selection("disc|sphere"),
                   "user: disc (mass per thickness) or sphere (quasi-2D, §3.1)");
  ph.declare_entry("Thickness", "0.1", Double(0), "user: out-of-plane thickness [m]");
  ph.declare_entry("Young's modulus", "6e8", Double(0),
                   "user: E of kn = E 2r1r2/(r1+r2) (2.7) [Pa]");
  ph.declare_entry("Stiffness ratio", "0.8", Double(0), "user: kt/kn (2.10) [-]");
  ph.declare_entry("Friction", "0.5463", Double(0), "user: mu = tan(phi) between grains [-]");
  ph.declare_entry("Confining pressure", "1e5", Double(0),
                   "user: isotropic stress of the prepared REV [Pa]");
  ph.declare_entry("Rolling coefficient", "0", Double(0),
                   "Any preset: mu_r of the rolling resistance, |M_r| <= mu_r R_r F_n (0: none; "
                   "not in the thesis) [-]");
  ph.declare_entry("Rolling stiffness ratio", "1", Double(0),
                   "Any preset: beta_r in k_r = beta_r k_n R_r^2, R_r = r1 r2/(r1+r2) [-]");
  ph.declare_entry("Damping", "0.1", Double(0, 0.99), "user: Cundall local damping (2.29) [-]");
  ph.declare_entry("Seed", "1", Integer(0), "Random seed of the packing [-]");
  ph.declare_entry("Library", "", dealii::Patterns::Anything(),
                   "Folder of prepared REVs (empty: $MESOGRAN_REV_LIBRARY, else "
                   "~/.cache/mesogran/rev); a sample is prepared once per parameter set");
  ph.leave_subsection();

  ph.enter_subsection("Driving");
  ph.declare_entry("Steps per strain", "1e5", Double(0),
                   "DEM steps per unit of the largest strain increment component [-]");
  ph.declare_entry("Min steps", "2", Integer(1), "Fewest straining steps per REV call [-]");
  ph.declare_entry("Max steps", "20000", Integer(1),
                   "Most straining steps per call; more cuts the load step [-]");
  ph.declare_entry("Relax max steps", "0", Integer(0),
                   "Hold with the cell at rest after straining, at most this many steps (0: no "
                   "hold, as Guo & Zhao) [-]");
  ph.declare_entry("Check interval", "50", Integer(1), "Steps between steadiness checks [-]");
  ph.declare_entry("Stress tolerance", "1e-3", Double(0),
                   "Steady when the stress changed by less than this fraction between checks [-]");
  ph.declare_entry("Unbalanced tolerance", "1", Double(0),
                   "and the unbalanced force (2.30) is below this (1: stress alone) [-]");
  ph.declare_entry("Kinetic stress", "true", Bool(), "Love-Weber stress with sum m v'(x)v'");
  ph.declare_entry("Tangent", "contact", Selection("contact|contact-sliding|perturbation"),
                   "contact: sum (kn n(x)l(x)n(x)l + kt t(x)l(x)t(x)l)/V; contact-sliding: "
                   "without kt at sliding contacts; perturbation: finite differences");
  ph.declare_entry("Perturbation", "-2e-5", Double(), "Strain of the perturbation tangent [-]");
  ph.declare_entry("Retry with perturbation", "true", Bool(),
                   "A step that fails with a contact tangent is tried once more with the "
                   "perturbation tangent (quadratic-like convergence, 4 REV runs per call) "
                   "before it is cut");
  ph.declare_entry("Threads", "1", Integer(1, 256), "Threads over the REVs of each rank [-]");
  ph.leave_subsection();

  ph.enter_subsection("Loading");
  ph.declare_entry("Type", "axial-compression",
                   Selection("axial-compression|gravity-increase|gravity-rotation"),
                   "biaxial: axial-compression (load = axial strain); slope: gravity-increase "
                   "(load = gravity factor) or gravity-rotation (load = angle, deg)");
  ph.declare_entry("Confining pressure", "-1", Double(),
                   "Traction on the sides (biaxial) or surface (slope); negative: the REV's [Pa]");
  ph.declare_entry("Gravity", "9.81", Double(0), "slope: magnitude of gravity [m/s^2]");
  ph.declare_entry("Ramp steps", "8", Integer(1),
                   "gravity-rotation: steps that bring gravity from 0 to its magnitude at the "
                   "Start angle before the rotation [-]");
  ph.declare_entry("Start", "0.001", Double(), "First load level [load unit]");
  ph.declare_entry("Step", "0.001", Double(0), "Load increment [load unit]");
  ph.declare_entry("Min step", "1.25e-4", Double(0), "A step cut below this ends the run");
  ph.declare_entry("Easy iterations", "6", Integer(1),
                   "After a cut, a step that converged within this many Newton iterations lets "
                   "the next one grow by 1.5, up to Step [-]");
  ph.declare_entry("End", "0.004", Double(), "Last load level [load unit]");
  ph.declare_entry("Control", "load", Selection("load|displacement"),
                   "slope: load (each step raises the load by Step) or displacement (after the "
                   "first step, at Start, each step moves the crest by Displacement step and "
                   "the load is an unknown: the run follows the load through its peak)");
  ph.declare_entry("Displacement step", "1e-3", Double(0),
                   "displacement control: crest displacement per step, downwards "
                   "(gravity-increase) or downslope (gravity-rotation) [m]");
  ph.declare_entry("Min displacement step", "1.25e-4", Double(0),
                   "displacement control: a step cut below this ends the run [m]");
  ph.declare_entry("Max displacement", "0.1", Double(0),
                   "displacement control: the run ends when the crest has moved this far [m]");
  ph.declare_entry("Peak drop", "0.1", Double(0, 1),
                   "displacement control: the run ends once the load has fallen this fraction "
                   "below its peak [-]");
  ph.leave_subsection();

  ph.enter_subsection("Solver");
  ph.declare_entry("Tolerance", "1e-4", Double(0),
                   "Newton: |residual| / |forces| (the REV stress is noisy below ~1e-6) [-]");
  ph.declare_entry("Correction tolerance", "0", Double(0),
                   "Newton also stops when |correction| / |step displacement| is below this "
                   "(0: off; Guo & Zhao use 1e-2) [-]");
  ph.declare_entry("Max iterations", "15", Integer(1), "Newton iterations per step [-]");
  ph.declare_entry("Line search", "false", Bool(),
                   "Backtracking on the residual norm (each trial runs every REV)");
  ph.declare_entry("Linear solver", "mumps", Selection("mumps|gmres-amg"), "PETSc solver");
  ph.leave_subsection();

  ph.enter_subsection("Meso analysis");
  ph.declare_entry("Enabled", "true", Bool(), "Loops, meso W2, kinetic energy and bursts per REV");
  ph.declare_entry("Burst threshold", "5", Double(0),
                   "k: a grain bursts above k x the REV's mean grain kinetic energy [-]");
  ph.declare_entry("Burst min grains", "5", Integer(1), "Smallest cluster counted [-]");
  ph.declare_entry("Burst gap", "0.1", Double(0),
                   "Neighbours in a burst: gap below this fraction of r_i + r_j [-]");
  ph.leave_subsection();

  ph.enter_subsection("Output");
  ph.declare_entry("Plots", "true", Bool(), "PNG plots of timeseries.csv (gnuplot)");
  ph.declare_entry("Field interval", "1", Integer(0), "Steps between field files (0: last) [-]");
  ph.declare_entry("Checkpoint interval", "0", Integer(0),
                   "Steps between checkpoints of every REV and the mesh (0: at the end) [-]");
  ph.declare_entry("Rebalance interval", "0", Integer(0),
                   "Steps between load-balance checks on several ranks (0: never) [-]");
  ph.declare_entry("Rebalance threshold", "1.2", Double(1),
                   "Repartition (through a checkpoint) when the busiest rank's REV time since "
                   "the last check exceeds the mean by this factor [-]");
  ph.leave_subsection();
}

namespace {

coupling::RevSampleSpec rev_spec(const SceneParameters& prm) {
  const std::string preset = prm.get("REV/Preset");
  coupling::RevSampleSpec s =
      preset == "thesis" ? coupling::thesis_spec() : coupling::guo_zhao_spec();
  s.grains = prm.get_integer("REV/Grains");
  s.seed = static_cast<std::uint64_t>(prm.get_integer("REV/Seed"));
  if (preset == "user") {
    s.mean_radius = prm.positive("REV/Mean radius");
    s.size_ratio = prm.get_double("REV/Size ratio");
    s.density = prm.positive("REV/Density");
    s.mass_model =
        prm.get("REV/Mass model") == "disc" ? dem::MassModel::kDisc : dem::MassModel::kSphere;
    s.thickness = prm.positive("REV/Thickness");
    s.young = prm.positive("REV/Young's modulus");
    s.stiffness_ratio = prm.get_double("REV/Stiffness ratio");
    s.friction = prm.get_double("REV/Friction");
    s.pressure = prm.positive("REV/Confining pressure");
    s.damping = prm.get_double("REV/Damping");
  }
  s.rolling_coefficient = prm.get_double("REV/Rolling coefficient");
  s.rolling_stiffness_ratio = prm.positive("REV/Rolling stiffness ratio");
  return s;
}

std::string library_dir(const SceneParameters& prm) {
  std::string d = prm.get("REV/Library");
  return d.empty() ? coupling::default_library_dir() : d;
}

// The checkpoint files of rank r in folder ckpt: the solver's state and the REVs'.
std::string solid_file(const std::string& ckpt, unsigned r) {
  return ckpt + "/solid_" + std::to_string(r) + ".bin";
}
std::string revs_file(const std::string& ckpt, unsigned r) {
  return ckpt + "/revs_" + std::to_string(r) + ".h5";
}
// Those of every rank of a run on ranks ranks: {solid files, REV files}.
std::pair<std::vector<std::string>, std::vector<std::string>>
checkpoint_files(const std::string& ckpt, unsigned ranks) {
  std::pair<std::vector<std::string>, std::vector<std::string>> f;
  for (unsigned r = 0; r < ranks; ++r) {
    f.first.push_back(solid_file(ckpt, r));
    f.second.push_back(revs_file(ckpt, r));
  }
  return f;
}

// Repartitions the cells so that each weighs the REV seconds its points have cost so far (the
// files of RevLaw::save, any rank count): a collective call.
void repartition_by_cost(fem::Triangulation& tria, const std::vector<std::string>& rev_files) {
  const std::map<std::string, double> cost = coupling::RevLaw::saved_cell_costs(rev_files);
  double mean = 0;
  for (const auto& c : cost)
    mean += c.second / static_cast<double>(cost.size());
  auto weights =
      tria.signals.weight.connect([&](const dealii::Triangulation<2>::cell_iterator& cell,
                                      const dealii::Triangulation<2>::CellStatus) -> unsigned {
        const auto it = cost.find(cell->id().to_string());
        if (it == cost.end() || !(mean > 0)) return 1000;
        return static_cast<unsigned>(std::max(1L, std::lround(1000 * it->second / mean)));
      });
  tria.repartition();
  weights.disconnect();
}

// The REV driving, tangent, threads and meso-analysis from the Driving and Meso sections.
coupling::RevLawSettings rev_law_settings(const SceneParameters& prm, const RunOptions& options) {
  coupling::RevLawSettings settings;
  settings.driving.steps_per_strain = prm.get_double("Driving/Steps per strain");
  settings.driving.min_steps = prm.get_integer("Driving/Min steps");
  settings.driving.max_steps = prm.get_integer("Driving/Max steps");
  settings.driving.relax_max_steps = prm.get_integer("Driving/Relax max steps");
  settings.driving.check_interval = prm.get_integer("Driving/Check interval");
  settings.driving.stress_tolerance = prm.get_double("Driving/Stress tolerance");
  settings.driving.unbalanced_tolerance = prm.get_double("Driving/Unbalanced tolerance");
  settings.driving.kinetic_stress = prm.get_bool("Driving/Kinetic stress");
  const std::string tangent = prm.get("Driving/Tangent");
  settings.tangent = tangent == "perturbation"      ? coupling::TangentKind::kPerturbation
                     : tangent == "contact-sliding" ? coupling::TangentKind::kContactSliding
                                                    : coupling::TangentKind::kContact;
  settings.perturbation = prm.get_double("Driving/Perturbation");
  if (settings.perturbation == 0) throw prm.invalid("Driving/Perturbation", "must not be zero");
  settings.threads =
      options.threads > 0 ? options.threads : static_cast<int>(prm.get_integer("Driving/Threads"));
  settings.meso = prm.get_bool("Meso analysis/Enabled");
  settings.meso_settings.burst_threshold = prm.get_double("Meso analysis/Burst threshold");
  settings.meso_settings.burst_gap = prm.get_double("Meso analysis/Burst gap");
  settings.meso_settings.burst_min_grains =
      static_cast<int>(prm.get_integer("Meso analysis/Burst min grains"));
  return settings;
}

} // namespace

int run_multiscale(const SceneParameters& prm, const RunOptions& options) {
  const MpiSession mpi;
  const MPI_Comm comm = MPI_COMM_WORLD;
  const unsigned rank = dealii::Utilities::MPI::this_mpi_process(comm);
  const unsigned ranks = dealii::Utilities::MPI::n_mpi_processes(comm);
  const bool root = rank == 0;
  const auto t0 = std::chrono::steady_clock::now();

  // ---- Input, all checked before anything runs.
  const bool biaxial = prm.get("Geometry/Type") == "biaxial";
  const std::string loading = prm.get("Loading/Type");
  if (biaxial != (loading == "axial-compression"))
    throw prm.invalid("Loading/Type", biaxial ? "a biaxial sample is loaded by axial-compression"
                                              : "a slope is loaded by gravity-increase or "
                                                "gravity-rotation");
  const coupling::RevSampleSpec spec = rev_spec(prm);
  const coupling::RevLawSettings settings = rev_law_settings(prm, options);
  const double start = prm.get_double("Loading/Start"), end = prm.get_double("Loading/End");
  double step = prm.positive("Loading/Step");
  const double max_step = step;
  const long easy = prm.get_integer("Loading/Easy iterations");
  const double min_step = prm.positive("Loading/Min step");
  if (!(end > start)) throw prm.invalid("Loading/End", "must exceed Start");
  if (min_step > step) throw prm.invalid("Loading/Min step", "must not exceed Step");
  if (loading == "gravity-rotation" && !(start >= 0 && end < 90))
    throw prm.invalid("Loading/End", "gravity angles must lie in [0, 90) degrees");
  const double pressure = prm.get_double("Loading/Confining pressure") < 0
                              ? spec.pressure
                              : prm.get_double("Loading/Confining pressure");
  const double gravity = prm.get_double("Loading/Gravity");
  const long ramp_steps = prm.get_integer("Loading/Ramp steps");
  // Displacement control: the crest moves down (gravity-increase) or downslope, towards the toe
  // on the right (gravity-rotation), by dstep per step; the load level is found.
  const bool controlled = prm.get("Loading/Control") == "displacement";
  if (controlled && biaxial)
    throw prm.invalid("Loading/Control", "a biaxial sample is driven by its platen; "
                                         "displacement control is for slopes");
  double dstep = prm.positive("Loading/Displacement step");
  const double max_dstep = dstep, min_dstep = prm.positive("Loading/Min displacement step");
  if (controlled && min_dstep > dstep)
    throw prm.invalid("Loading/Min displacement step", "must not exceed Displacement step");
  const double max_displacement = prm.positive("Loading/Max displacement");
  const double peak_drop = prm.get_double("Loading/Peak drop");
  const unsigned component = loading == "gravity-rotation" ? 0 : 1;
  const double sense = loading == "gravity-rotation" ? 1.0 : -1.0;
  double peak = -std::numeric_limits<double>::infinity(), peak_moved = 0;
  fem::NewtonSettings newton;
  newton.tolerance = prm.positive("Solver/Tolerance");
  newton.correction_tolerance = prm.get_double("Solver/Correction tolerance");
  newton.max_iterations = static_cast<unsigned>(prm.get_integer("Solver/Max iterations"));
  newton.line_search = prm.get_bool("Solver/Line search");
  newton.linear_solver = prm.get("Solver/Linear solver");
  const long field_interval = prm.get_integer("Output/Field interval");
  const long checkpoint_interval = prm.get_integer("Output/Checkpoint interval");
  const long rebalance_interval = prm.get_integer("Output/Rebalance interval");
  const double rebalance_threshold = prm.get_double("Output/Rebalance threshold");
  const auto degree = static_cast<unsigned>(prm.get_integer("Geometry/Degree"));
  const auto gauss = static_cast<unsigned>(prm.get_integer("Geometry/Gauss points"));

  // The folder is checked before minutes of REV preparation (every rank sees the same files).
  RunDirectory::require(options.dir(), options.folder_use());
  if (options.check_only) return 0;

  // ---- The prepared REV: rank 0 prepares it once for the library, the others read it.
  const std::string library = library_dir(prm);
  dem::Simulation sample;
  bool prepared = false;
  if (root) sample = coupling::load_or_prepare(spec, library, &prepared);
  MPI_Barrier(comm);
  if (!root) sample = coupling::load_or_prepare(spec, library);
  const double rev_volume = sample.cell.area() * sample.thickness;

  // ---- Mesh, boundary conditions, solver.
  fem::Triangulation tria(comm);
  std::vector<fem::DisplacementBC> bcs;
  std::vector<fem::TractionBC> tractions;
  const auto confine = [pressure](const dealii::Point<2>&, const fem::Vec2& n) {
    return -pressure * n;
  };
  double width = 0, height = prm.positive("Geometry/Height");
  double level = start; // load level of the step being solved
  if (biaxial) {
    width = prm.positive("Geometry/Width");
    fem::make_rectangle(tria, width, height,
                        static_cast<unsigned>(prm.get_integer("Geometry/Cells x")),
                        static_cast<unsigned>(prm.get_integer("Geometry/Cells y")));
    // Smooth platens (Guo & Zhao): base and top on rollers, the top pushed down by
    // level * height; the centre of the base pinned against sliding; sides confined.
    const double centre = 0.5 * width, tol = 1e-9 * width;
    bcs.push_back({fem::kBottom, false, true, {}, {}});
    bcs.push_back({fem::kSurface,
                   false,
                   true,
                   [&level, height](const dealii::Point<2>&) {
                     fem::Vec2 u;
                     u[1] = -level * height;
                     return u;
                   },
                   {}});
    bcs.push_back({fem::kBottom, true, false, {}, [centre, tol](const dealii::Point<2>& p) {
                     return std::fabs(p[0] - centre) < tol;
                   }});
    tractions.push_back({fem::kLeft, confine});
    tractions.push_back({fem::kRight, confine});
  } else {
    fem::SlopeGeometry geo;
    geo.height = height;
    geo.angle_deg = prm.positive("Geometry/Angle");
    if (geo.angle_deg >= 90) throw prm.invalid("Geometry/Angle", "must lie below 90 degrees");
    geo.crest_width = prm.get_double("Geometry/Crest width");
    geo.toe_width = prm.get_double("Geometry/Toe width");
    geo.foundation_depth = prm.get_double("Geometry/Foundation depth");
    if (geo.toe_width > 0 && geo.foundation_depth == 0)
      throw prm.invalid("Geometry/Toe width",
                        "a toe width needs a foundation (Foundation depth > 0)");
    geo.cells_per_height = static_cast<unsigned>(prm.get_integer("Geometry/Cells per height"));
    try {
      fem::make_slope(tria, geo);
    } catch (const std::invalid_argument& e) {
      throw prm.invalid("Geometry/Height", e.what());
    }
    // Base fixed, sides on rollers; the free surface carries the REVs' confinement, which
    // balances their initial isotropic stress (a surcharge p on the slope).
    bcs.push_back({fem::kBottom, true, true, {}, {}});
    bcs.push_back({fem::kLeft, true, false, {}, {}});
    bcs.push_back({fem::kRight, true, false, {}, {}});
    tractions.push_back({fem::kSurface, confine});
  }
  // ---- A continued run: the checkpoint's progress, and the cells repartitioned by the REV
  // cost measured so far (each cell weighs its REVs' seconds), on any number of ranks.
  const std::string dir = options.resume_dir.empty() ? options.out_dir : options.resume_dir;
  const std::string ckpt = dir + "/checkpoint";
  const bool resumed = !options.resume_dir.empty();
  std::unique_ptr<RunDirectory> run;
  long steps = 0;
  double converged_level = std::nan("");
  std::vector<std::string> solid_files, rev_files;
  double resumed_ramp = 1;
  if (resumed) {
    std::ifstream meta(ckpt + "/progress.json");
    if (!meta)
      throw InputError("no checkpoint to resume from", ckpt + "/progress.json", 0, "--resume");
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(meta);
    } catch (const std::exception& e) {
      throw InputError(std::string("the checkpoint cannot be read: ") + e.what(),
                       ckpt + "/progress.json", 0, "--resume");
    }
    std::tie(solid_files, rev_files) = checkpoint_files(ckpt, j.at("ranks").get<unsigned>());
    steps = j.at("steps").get<long>();
    converged_level = j.at("level").get<double>();
    step = j.at("step").get<double>();
    resumed_ramp = j.value("ramp", 1.0);
    dstep = j.value("displacement_step", dstep);
    peak = j.value("peak", peak);
    peak_moved = j.value("peak_displacement", peak_moved);
    level = resumed_ramp < 1 ? converged_level : std::min(converged_level + step, end);
    repartition_by_cost(tria, rev_files);
  }
  // Control point: the top right corner of a biaxial sample, the crest of a slope.
  const dealii::Point<2> control =
      biaxial ? dealii::Point<2>(width, height)
              : dealii::Point<2>(prm.get_double("Geometry/Crest width"), height);
  // The bulk density of the continuum is the REV's: grain mass over cell volume.
  double mass = 0;
  for (double m : sample.grains.m)
    mass += m;
  // The REVs and the solver of the current partition; rebuilt from a checkpoint after a
  // repartition (the REVs of a cell then live on its new rank).
  std::unique_ptr<coupling::RevLaw> law;
  std::unique_ptr<fem::QuasiStaticSolid> solid;
  const auto build = [&](const std::vector<std::string>& solid_in,
                         const std::vector<std::string>& revs_in) {
    solid.reset();
    law = std::make_unique<coupling::RevLaw>(sample, settings);
    solid = std::make_unique<fem::QuasiStaticSolid>(tria, *law, biaxial ? 0.0 : mass / rev_volume,
                                                    degree, bcs, newton, false, gauss);
    solid->use_point_state_law(*law);
    solid->set_tractions(tractions);
    if (!solid_in.empty()) {
      solid->load(solid_in);
      law->load(revs_in);
    }
  };
  build(solid_files, rev_files);
  // (biaxial: no gravity, the sample is weightless, density 0)
  const auto gravity_at = [&](double lv) { return gravity_of_loading(loading, gravity, lv); };
  if (root) {
    run = std::make_unique<RunDirectory>(dir, options.folder_use());
    io::write_atomically(run->file("parameters.prm"), parameters_text(prm, options, steps));
    std::filesystem::create_directories(dir + "/fields");
    std::filesystem::create_directories(ckpt);
  }
  MPI_Barrier(comm);
  const std::vector<std::string> columns{"step",
                                         "load",
                                         "iterations",
                                         "residual",
                                         "sigma_xx",
                                         "sigma_yy",
                                         "sigma_xy",
                                         "eps_xx",
                                         "eps_yy",
                                         "W2_macro",
                                         "W2_macro_negative_fraction",
                                         "W2_meso_grain",
                                         "W2_meso_weber",
                                         "W2_meso_negative_fraction",
                                         "kinetic",
                                         "kinetic_term",
                                         "bursts",
                                         "loops_L3",
                                         "loops_L4",
                                         "loops_L5",
                                         "loops_L6plus",
                                         "rev_calls",
                                         "rev_dem_steps",
                                         "rev_seconds",
                                         "ms_per_rev_call",
                                         "step_seconds",
                                         "not_steady",
                                         "cuts",
                                         "ux_control",
                                         "uy_control"};
  std::unique_ptr<io::TimeSeries> csv;
  if (root) csv = std::make_unique<io::TimeSeries>(run->file("timeseries.csv"), columns, resumed);
  const auto n_points = dealii::Utilities::MPI::sum(law->keys().size(), comm);
  if (root)
    std::fprintf(stderr,
                 "multiscale: %s, %u Gauss points (REVs) of %zu grains on %u rank(s) x %d "
                 "thread(s); REV %s %s\n",
                 biaxial ? "biaxial" : "slope", static_cast<unsigned>(n_points),
                 sample.grains.size(), ranks, settings.threads,
                 prepared ? "prepared into" : "read from",
                 coupling::library_path(spec, library).c_str());

  // ---- Load steps.
  std::vector<std::pair<double, std::string>> gauss_pvd, mesh_pvd;
  W2Record record(law->keys().size(), rev_volume, settings.meso, settings.driving.kinetic_stress);
  long cuts = 0, cuts_here = 0, retries = 0;
  const bool retry = prm.get_bool("Driving/Retry with perturbation");
  bool limit = false;
  std::string failure, ended = "end of the loading";
  std::vector<std::string> gauss_names;
  const auto write_fields = [&](double at) {
    const GaussFields g = gauss_fields(*law, settings.driving.kinetic_stress, rank);
    const auto& x = g.x;
    const auto& f = g.fields;
    char piece[64];
    std::snprintf(piece, sizeof piece, "gauss_%04ld_%03u.vtu", steps, rank);
    write_gauss_piece(dir + "/fields/" + piece, x, f);
    const std::string mesh =
        solid->write_vtu(dir + "/fields", "mesh", static_cast<unsigned>(steps));
    if (!root) return;
    std::vector<std::string> pieces, fnames;
    for (unsigned r = 0; r < ranks; ++r) {
      std::snprintf(piece, sizeof piece, "gauss_%04ld_%03u.vtu", steps, r);
      pieces.push_back(piece);
    }
    for (const auto& c : f)
      fnames.push_back(c.first);
    char record[64];
    std::snprintf(record, sizeof record, "gauss_%04ld.pvtu", steps);
    write_gauss_record(dir + "/fields/" + record, pieces, fnames);
    gauss_pvd.emplace_back(at, std::string("fields/") + record);
    mesh_pvd.emplace_back(at, "fields/" + mesh);
    for (const auto& [file, list] : {std::make_pair(std::string("gauss.pvd"), &gauss_pvd),
                                     std::make_pair(std::string("mesh.pvd"), &mesh_pvd)}) {
      std::ostringstream o;
      dealii::DataOutBase::write_pvd_record(o, *list);
      io::write_atomically(dir + "/" + file, o.str());
    }
  };
  double ramp = 1; // fraction of the gravity magnitude applied (gravity-rotation's first phase)
  const auto write_checkpoint = [&]() {
    solid->save(solid_file(ckpt, rank));
    law->save(revs_file(ckpt, rank));
    MPI_Barrier(comm); // every piece is on disk before the progress record names it
    if (!root) return;
    nlohmann::json j;
    j["steps"] = steps;
    j["level"] = converged_level;
    j["step"] = step;
    j["ranks"] = ranks;
    j["ramp"] = ramp;
    if (controlled) {
      j["displacement_step"] = dstep;
      j["peak"] = peak;
      j["peak_displacement"] = peak_moved;
    }
    io::write_atomically(ckpt + "/progress.json", j.dump(2) + "\n");
  };

  bool fields_current = false;
  // REV seconds of the laws before the last repartition, and the balance check's mark.
  double seconds_before = 0, balance_mark = 0;
  nlohmann::json rebalances = nlohmann::json::array();
  double rev_seconds_total = 0;
  long rev_calls_total = 0;
  std::vector<double> step_seconds_all, ms_per_call_all;
  // gravity-rotation brings gravity on at the Start angle first (the tilt test's deposit).
  ramp = loading == "gravity-rotation" ? 1.0 / static_cast<double>(ramp_steps) : 1.0;
  if (resumed)
    ramp = std::min(1.0,
                    resumed_ramp < 1 ? resumed_ramp + 1.0 / static_cast<double>(ramp_steps) : 1.0);
  // The ramp of the last committed step: displacement control starts once the committed
  // state carries the whole gravity.
  double committed_ramp = resumed ? resumed_ramp : 0.0;
  install_stop_handlers();
  while (level <= end + 1e-12 * std::fabs(end)) {
    // SIGINT / SIGTERM on any rank: every rank checkpoints and stops.
    if (dealii::Utilities::MPI::max(stop_requested() ? 1 : 0, comm) > 0) {
      if (!std::isnan(converged_level)) write_checkpoint();
      if (root) run->finish("interrupted (checkpoint written)");
      return 3;
    }
    const auto ts = std::chrono::steady_clock::now();
    const double sec0 = law->seconds();
    const long calls0 = law->calls();
    // Under displacement control every step after the first (and after gravity-rotation's
    // ramp) finds its load level from the committed one.
    const bool by_displacement = controlled && !std::isnan(converged_level) && committed_ramp >= 1;
    double reached = converged_level;
    const fem::StepReport r =
        by_displacement ? solid->solve(gravity_at, reached, {control, component, sense * dstep})
                        : solid->solve(ramp * gravity_at(level));
    if (!r.converged && ramp < 1) { // the body load alone is too much for the slope
      failure = "gravity ramp at " + std::to_string(ramp) + " of its magnitude: " + r.failure;
      limit = true;
      break;
    }
    if (!r.converged && retry && law->tangent() != coupling::TangentKind::kPerturbation) {
      if (root && options.progress)
        std::fprintf(stderr, "load %.6g: %s; retried with the perturbation tangent\n", level,
                     r.failure.c_str());
      law->set_tangent(coupling::TangentKind::kPerturbation);
      ++retries;
      continue;
    }
    law->set_tangent(settings.tangent); // back to the scene's tangent after a retry
    if (!r.converged) {
      ++cuts, ++cuts_here;
      failure = r.failure;
      if (root && options.progress)
        std::fprintf(stderr, "load %.6g: %s; the step is halved\n", level, failure.c_str());
      if (by_displacement) {
        dstep *= 0.5;
        if (dstep < min_dstep) {
          limit = true;
          break;
        }
        continue;
      }
      step *= 0.5;
      if (step < min_step) {
        limit = true;
        break;
      }
      level = (std::isnan(converged_level) ? start - 2 * step : converged_level) + step;
      if (std::isnan(converged_level)) level = start * std::pow(0.5, double(cuts_here));
      continue;
    }
    solid->commit();
    ++steps;
    if (by_displacement) level = reached;
    converged_level = level;
    committed_ramp = ramp;
    const double step_seconds = dealii::Utilities::MPI::max(
        std::chrono::duration<double>(std::chrono::steady_clock::now() - ts).count(), comm);

    // Point statistics of the step, area-weighted over every rank.
    std::array<double, W2Record::kSums> sums = record.add_step(*law, level);
    const fem::Vec2 u_control = solid->displacement_near(control); // collective
    dealii::Utilities::MPI::sum(dealii::ArrayView<const double>(sums.data(), sums.size()), comm,
                                dealii::ArrayView<double>(sums.data(), sums.size()));
    const double area = sums[0];
    const double secs = dealii::Utilities::MPI::sum(law->seconds() - sec0, comm);
    const long calls = dealii::Utilities::MPI::sum(law->calls() - calls0, comm);
    rev_seconds_total += secs, rev_calls_total += calls;
    step_seconds_all.push_back(step_seconds);
    if (calls > 0) ms_per_call_all.push_back(1e3 * secs / static_cast<double>(calls));
    const std::vector<double> row = {double(steps),
                                     level,
                                     double(r.iterations),
                                     r.residual,
                                     sums[1] / area,
                                     sums[2] / area,
                                     sums[3] / area,
                                     sums[4] / area,
                                     sums[5] / area,
                                     sums[6] / area,
                                     sums[7] / area,
                                     sums[8] / area,
                                     sums[9] / area,
                                     sums[10] / area,
                                     sums[11],
                                     sums[12] / area,
                                     sums[17],
                                     sums[13] / area,
                                     sums[14] / area,
                                     sums[15] / area,
                                     sums[16] / area,
                                     double(calls),
                                     sums[18],
                                     secs,
                                     calls > 0 ? 1e3 * secs / double(calls) : 0.0,
                                     step_seconds,
                                     sums[19],
                                     double(cuts_here),
                                     u_control[0],
                                     u_control[1]};
    append_on_root(csv.get(), row, comm);
    if (root) {
      if (options.progress)
        std::fprintf(stderr,
                     "step %ld  load %.5g  Newton %u  syy %.4g  W2 macro %.3g meso %.3g  "
                     "%.2f s (%.2f ms per REV call)\n",
                     steps, level, r.iterations, sums[2] / area, sums[6] / area, sums[8] / area,
                     step_seconds, calls > 0 ? 1e3 * secs / double(calls) : 0.0);
    }
    cuts_here = 0;
    fields_current = false;
    if (field_interval > 0 && steps % field_interval == 0) {
      write_fields(level);
      fields_current = true;
    }
    if (checkpoint_interval > 0 && steps % checkpoint_interval == 0) write_checkpoint();
    if (rebalance_interval > 0 && ranks > 1 && steps % rebalance_interval == 0) {
      // The busiest rank's REV time since the last check against the mean: above the
      // threshold the cells are repartitioned by their measured cost, through a checkpoint.
      const double mine = seconds_before + law->seconds() - balance_mark;
      const auto m = dealii::Utilities::MPI::min_max_avg(mine, comm);
      balance_mark = seconds_before + law->seconds();
      if (m.avg > 0 && m.max / m.avg > rebalance_threshold) {
        write_checkpoint();
        const auto [s_files, r_files] = checkpoint_files(ckpt, ranks);
        seconds_before += law->seconds();
        const std::size_t before = law->keys().size();
        solid.reset();
        law.reset();
        repartition_by_cost(tria, r_files);
        build(s_files, r_files);
        record.reattach(law->keys().size());
        balance_mark = seconds_before;
        nlohmann::json e;
        e["step"] = steps;
        e["imbalance"] = m.max / m.avg;
        e["points_before"] = dealii::Utilities::MPI::gather(comm, before, 0);
        e["points_after"] = dealii::Utilities::MPI::gather(comm, law->keys().size(), 0);
        rebalances.push_back(e);
        if (root && options.progress)
          std::fprintf(stderr, "step %ld: REV time imbalance %.2f; cells repartitioned\n", steps,
                       m.max / m.avg);
      }
    }
    if (ramp < 1) { // still bringing gravity on at the Start angle
      ramp = std::min(1.0, ramp + 1.0 / static_cast<double>(ramp_steps));
      continue;
    }
    if (controlled) {
      const double moved = sense * u_control[component];
      if (level > peak) peak = level, peak_moved = moved;
      if (level >= end - 1e-12 * std::fabs(end)) break;
      if (moved >= max_displacement) {
        ended = "the crest moved Max displacement";
        break;
      }
      if (level < (1 - peak_drop) * peak) {
        ended = "the load fell Peak drop below its peak";
        break;
      }
      if (r.iterations <= static_cast<unsigned>(easy)) dstep = std::min(1.5 * dstep, max_dstep);
      continue;
    }
    if (level >= end - 1e-12 * std::fabs(end)) break;
    if (r.iterations <= static_cast<unsigned>(easy)) step = std::min(1.5 * step, max_step);
    level = std::min(level + step, end);
  }
  if (!std::isnan(converged_level)) {
    if (!fields_current) write_fields(converged_level);
    write_checkpoint();
  }

  // ---- Macro vs meso W2 report (gathered on rank 0).
  const auto gather = [&](const std::vector<double>& v) {
    std::vector<double> out;
    for (const auto& part : dealii::Utilities::MPI::gather(comm, v, 0))
      out.insert(out.end(), part.begin(), part.end());
    return out;
  };
  const std::vector<double> macro = gather(record.macro), meso = gather(record.meso),
                            gap = gather(record.gap), kin = gather(record.kinetic_term);
  const auto first = [&](const W2Record::Vanish& v) {
    // The earliest level over ranks, with its point.
    const auto m = dealii::Utilities::MPI::min_max_avg(std::isnan(v.level) ? 1e300 : v.level, comm);
    std::vector<double> xy{v.where[0], v.where[1]};
    xy = dealii::Utilities::MPI::broadcast(comm, xy, m.min_index);
    nlohmann::json j;
    j["load"] = m.min < 1e299 ? nlohmann::json(m.min) : nlohmann::json();
    j["point"] = m.min < 1e299 ? nlohmann::json(xy) : nlohmann::json();
    return j;
  };
  const nlohmann::json vanish_macro = first(record.first_macro),
                       vanish_grain = first(record.first_meso_grain),
                       vanish_weber = first(record.first_meso_weber);
  // REV time of every rank: the balance the partition achieved.
  const std::vector<double> rank_seconds =
      dealii::Utilities::MPI::gather(comm, seconds_before + law->seconds(), 0);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (root) {
    csv.reset();
    nlohmann::json j;
    j["geometry"] = biaxial ? "biaxial" : "slope";
    j["loading"] = loading;
    j["last_converged_load"] =
        std::isnan(converged_level) ? nlohmann::json() : nlohmann::json(converged_level);
    j["limit_reached"] = limit;
    j["why"] = limit ? "Newton failed at the smallest step: " + failure : ended;
    j["control"] = controlled ? "displacement" : "load";
    if (controlled && std::isfinite(peak)) {
      // The failure load of a displacement-controlled run: the peak of the load level.
      j["peak_load"] = peak;
      j["crest_displacement_at_peak"] = peak_moved;
    }
    j["steps"] = steps;
    j["cuts"] = cuts;
    j["perturbation_retries"] = retries;
    j["rebalances"] = rebalances;
    j["gauss_points"] = n_points;
    j["rev_grains"] = sample.grains.size();
    j["rev_library_file"] = coupling::library_path(spec, library);
    j["ranks"] = ranks;
    j["threads_per_rank"] = settings.threads;
    j["seconds"] = seconds;
    j["rev_calls"] = rev_calls_total;
    j["rev_seconds"] = rev_seconds_total;
    j["rev_seconds_per_rank"] = rank_seconds; // this session's (a resumed run starts at zero)
    j["median_step_seconds"] = median(step_seconds_all);
    j["median_ms_per_rev_call"] = median(ms_per_call_all);
    nlohmann::json w;
    w["first_macro_W2_nonpositive"] = vanish_macro;
    w["first_meso_W2_grain_nonpositive"] = vanish_grain;
    w["first_meso_W2_weber_nonpositive"] = vanish_weber;
    w["samples"] = macro.size();
    w["correlation_macro_meso_grain"] = correlation(macro, meso);
    w["correlation_gap_kinetic_term"] = correlation(gap, kin);
    w["note"] =
        "macro: dsigma:deps at the Gauss point (2.4); meso: loop-averaged W2 of (3.20) with the "
        "grain-averaged meso-stress (4.4); gap = macro - meso against the second-order kinetic "
        "term of (2.2) per unit REV volume, the term that separates them in (2.1)";
    j["second_order_work"] = w;
    describe_build(j);
    io::write_atomically(run->file("multiscale_report.json"), j.dump(2) + "\n");
    if (prm.get_bool("Output/Plots")) {
      const std::string unit = biaxial                         ? "axial strain [-]"
                               : loading == "gravity-rotation" ? "angle [deg]"
                                                               : "gravity factor [-]";
      draw_plots(dir, run->file("timeseries.csv"), columns,
                 {{"stress.png",
                   "Mean stress over the Gauss points",
                   "load",
                   {"sigma_xx", "sigma_yy"},
                   unit,
                   "stress [Pa] (tension positive)"},
                  {"second_order_work.png",
                   "Macro and meso second-order work",
                   "load",
                   {"W2_macro", "W2_meso_grain", "W2_meso_weber"},
                   unit,
                   "W2 [Pa]"},
                  {"cost.png", "Time per load step", "load", {"step_seconds"}, unit, "[s]"}});
    }
    if (controlled && std::isfinite(peak))
      std::printf("multiscale: displacement control, peak load %.6g at a crest displacement of "
                  "%.4g m; %s\n",
                  peak, peak_moved, limit ? "Newton failed at the smallest step" : ended.c_str());
    std::printf("multiscale: %s, last converged load %.6g after %ld steps (%ld cuts)%s; macro "
                "W2 <= 0 first at %s, meso at %s; median %.3f s per step, %.3f ms per REV call; "
                "%.1f s\n",
                biaxial ? "biaxial" : "slope", converged_level, steps, cuts,
                limit ? ", limit reached" : "", vanish_macro["load"].dump().c_str(),
                vanish_grain["load"].dump().c_str(), median(step_seconds_all),
                median(ms_per_call_all), seconds);
    run->finish(std::isnan(converged_level) ? "failed: no converged step" : "completed");
  }
  return std::isnan(converged_level) ? 4 : 0;
}

} // namespace mesogran::app
