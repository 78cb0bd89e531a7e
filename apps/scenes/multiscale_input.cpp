#include "apps/scenes/multiscale_input.hpp"

#include "apps/scenes/continuum_run.hpp"
#include "apps/scenes/multiscale.hpp"
#include "apps/scenes/sections.hpp"
#include "base/error.hpp"

namespace mesogran::app {

namespace {
// The REV's contact entries: Guo & Zhao's law (0.5 rad of friction), no walls, no dashpot.
const ContactSection::Defaults kRevContact{"6e8", "0.8", "28.64788975654116", nullptr, false};
} // namespace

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
  declare_slope_shape(ph, {"45", "0.1", "2"});
  ph.declare_entry("Degree", "1", Integer(1, 4),
                   "Polynomial degree of the elements [-]. Q2 with 2 x 2 Gauss points (Guo & "
                   "Zhao's reduced integration) has spurious zero-energy modes: Newton "
                   "corrections then wander in them; Q1 with 2 x 2 is fully integrated");
  ph.declare_entry("Gauss points", "2", Integer(1, 6),
                   "Gauss points per direction: one REV each (Guo & Zhao: 2 x 2) [-]");
  ph.leave_subsection();

  // The REV's grains and contact law are declared by the Sample and Contact sections' own
  // functions: one name, unit and default per quantity (friction as an angle, deg).
  ph.enter_subsection("REV");
  ph.declare_entry("Preset", "guo-zhao", Selection("guo-zhao|thesis|user"),
                   "guo-zhao: the REV of Guo & Zhao's FEMxDEM example (prepareRVE.py); thesis: "
                   "the thesis grains (S2 set); user: every entry below. A preset takes from "
                   "below only Number of grains, Seed, Library and the rolling entries");
  GrainSection::Defaults grains; // Guo & Zhao's REV (guo_zhao_spec)
  grains.count = "400";
  grains.mean_radius = "5e-3";
  grains.size_ratio = "2.3333333";
  grains.density = "2650";
  grains.mass_model = "disc";
  grains.thickness = "0.1";
  GrainSection::declare(ph, grains);
  ContactSection::declare(ph, kRevContact);
  ph.declare_entry("Confining pressure", "1e5", Double(0),
                   "user: isotropic stress of the prepared REV [Pa]");
  ph.declare_entry("Local damping", "0.1", Double(0, 0.99),
                   "user: Cundall local damping lambda_d (Eq. 2.29) of the REV runs [-]");
  // The names of earlier releases, still read (REV/Friction, a coefficient: apps/parameters.cpp).
  ph.declare_alias("Number of grains", "Grains", true);
  ph.declare_alias("Young modulus", "Young's modulus", true);
  ph.declare_alias("Local damping", "Damping", true);
  ph.declare_entry("Library seeds", "8", Integer(1, 10000),
                   "Samples in the REV library, seeds Seed ... Seed + this - 1; each Gauss point "
                   "draws one by a hash of its cell and index (the same on any partition) [-]");
  ph.declare_entry("Pressure range", "4", Double(1),
                   "A warning names the REVs whose mean pressure p leaves [p0 / this, this p0], "
                   "p0 the preparation's confining pressure; timeseries.csv counts them [-]");
  ph.declare_entry("Preparation stress", "isotropic", Selection("isotropic|geostatic"),
                   "isotropic: every REV prepared at the confining pressure p0; geostatic "
                   "(slope, gravity-increase): each Gauss point's REV prepared at its "
                   "isotropic overburden p0 + Start g rho depth, on a ladder of levels p0 r^k "
                   "(r: Geostatic level ratio); the run starts at gravity factor Start, where "
                   "Loading/Ramp steps bring on what the REVs miss of equilibrium");
  ph.declare_entry("Geostatic level ratio", "1.25", Double(1.01),
                   "geostatic: ratio of successive preparation pressures; a point takes the "
                   "nearest level, within a factor sqrt(ratio) of its own pressure [-]");
  ph.declare_entry("Geostatic lateral ratio", "1", Double(0.05, 1),
                   "geostatic: K0 = sigma_xx / sigma_yy of every level's REVs, whose pressure is "
                   "then their vertical stress; below 1 each is compressed frictionless to K0 "
                   "times it, then vertically with the run's friction at that lateral stress "
                   "(1: isotropic) [-]");
  ph.declare_entry("Envelope", "true", Bool(),
                   "Drive every library sample beside the run, off the mesh, by the area mean "
                   "of the Gauss points' gradient increments (a biaxial holds each sample's "
                   "lateral stress at the confinement): timeseries.csv and the report give "
                   "their q, mean, sd and range, against the run's q. Costs about 2-3 REV "
                   "calls per sample and step");
  ph.declare_entry("Library", "", dealii::Patterns::Anything(),
                   "Folder of prepared REVs (empty: $MESOGRAN_REV_LIBRARY, else "
                   "~/.cache/mesogran/rev); a sample is prepared once per parameter set");
  ph.leave_subsection();

  ph.enter_subsection("Driving");
  ph.declare_entry("Kinematics", "small-strain",
                   dealii::Patterns::Selection("small-strain|full-gradient|updated-lagrangian"),
                   "What an REV receives of its Gauss point's displacement-gradient increment: "
                   "small-strain, its symmetric part; full-gradient, all of it, the spin "
                   "included, so the REV's stress turns with the material; updated-lagrangian, "
                   "the full gradient measured on the mesh moved by the committed displacement, "
                   "with equilibrium and the confining traction on the moved mesh (Guo & "
                   "Zhao's FEMxDEM; docs/multiscale.md)");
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
                   "Start angle before the rotation; geostatic REVs (REV/Preparation stress): "
                   "steps that bring on their out-of-balance force at Start [-]");
  declare_load_steps(ph, {"0.001", "0.001", "1.25e-4", "0", "0.004", "6"});
  ph.declare_entry("Control", "load", Selection("load|displacement|arc-length"),
                   "slope: load (each step raises the load by Step), displacement (after the "
                   "first step, at Start, each step moves the crest by Displacement step and "
                   "the load is an unknown: the run follows the load through its peak) or "
                   "arc-length (after the first step each step is Displacement step long and "
                   "the gravity factor or angle is the unknown: the run follows the slope past "
                   "its peak, a snap-back of the crest included). biaxial: load (each step "
                   "moves the platen by Step of strain) or arc-length (after the first step, "
                   "at Start, each step is Displacement step long and the platen's motion is "
                   "an unknown: the run follows a snap-back)");
  declare_path_control(ph, "displacement control: crest displacement per step, downwards "
                           "(gravity-increase) or downslope (gravity-rotation); arc-length: the "
                           "root-mean-square nodal displacement of a step, about half the "
                           "platen's motion in a homogeneous sample [m]");
  ph.leave_subsection();

  declare_solver(ph, {"1e-4", "15", "false"});

  ph.enter_subsection("Meso analysis");
  ph.declare_entry("Enabled", "true", Bool(), "Loops, meso W2, kinetic energy and bursts per REV");
  BurstSection::declare(ph, {"5", "5"}); // the scenes' entries (threshold, min grains, gap)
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
  const bool user = preset == "user";
  coupling::RevSampleSpec s =
      preset == "thesis" ? coupling::thesis_spec() : coupling::guo_zhao_spec();
  const GrainSection g = GrainSection::parse(prm, "REV", user);
  const ContactSection c = ContactSection::parse(prm, "REV", kRevContact);
  s.grains = g.count;
  if (s.grains < static_cast<long>(kMinGrains))
    throw prm.invalid("REV/Number of grains",
                      "an REV needs at least " + std::to_string(kMinGrains) + " grains");
  s.seed = g.seed;
  if (user) {
    s.mean_radius = g.mean_radius;
    s.size_ratio = g.size_ratio;
    s.density = g.density;
    s.mass_model = g.mass_model;
    s.thickness = g.thickness;
    s.young = c.young;
    s.stiffness_ratio = c.stiffness_ratio;
    s.friction = c.friction();
    s.pressure = prm.positive("REV/Confining pressure");
    s.damping = prm.get_double("REV/Local damping");
  }
  s.rolling_coefficient = c.rolling_coefficient;
  s.rolling_stiffness_ratio = c.rolling_stiffness_ratio;
  return s;
}

} // namespace

std::string library_dir(const SceneParameters& prm) {
  std::string d = prm.get("REV/Library");
  return d.empty() ? coupling::default_library_dir() : d;
}

namespace {

// The REV driving, tangent, threads and meso-analysis from the Driving and Meso sections.
coupling::RevLawSettings rev_law_settings(const SceneParameters& prm, const RunOptions& options) {
  coupling::RevLawSettings settings;
  settings.driving.steps_per_strain = prm.get_double("Driving/Steps per strain");
  settings.full_gradient = prm.get("Driving/Kinematics") != "small-strain";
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
  const BurstSection burst = BurstSection::parse(prm, "Meso analysis");
  settings.meso_settings.burst_threshold = burst.threshold;
  settings.meso_settings.burst_gap = burst.gap;
  settings.meso_settings.burst_min_grains = burst.min_grains;
  return settings;
}

} // namespace

MultiscaleInput read_multiscale_input(const SceneParameters& prm, const RunOptions& options) {
  MultiscaleInput in;
  in.biaxial = prm.get("Geometry/Type") == "biaxial";
  in.loading = prm.get("Loading/Type");
  if (in.biaxial != (in.loading == "axial-compression"))
    throw prm.invalid("Loading/Type", in.biaxial ? "a biaxial sample is loaded by axial-compression"
                                                 : "a slope is loaded by gravity-increase or "
                                                   "gravity-rotation");
  in.spec = rev_spec(prm);
  in.library_seeds = static_cast<int>(prm.get_integer("REV/Library seeds"));
  in.pressure_range = prm.get_double("REV/Pressure range");
  in.envelope = prm.get_bool("REV/Envelope");
  in.geostatic = prm.get("REV/Preparation stress") == "geostatic";
  in.level_ratio = prm.get_double("REV/Geostatic level ratio");
  in.spec.lateral_ratio = prm.get_double("REV/Geostatic lateral ratio");
  if (!in.geostatic && in.spec.lateral_ratio != 1)
    throw prm.invalid("REV/Geostatic lateral ratio",
                      "a lateral ratio other than 1 needs REV/Preparation stress = geostatic");
  in.settings = rev_law_settings(prm, options);
  in.steps = read_load_steps(prm);
  if (in.loading == "gravity-rotation" && !(in.steps.start >= 0 && in.steps.end < 90))
    throw prm.invalid("Loading/End", "gravity angles must lie in [0, 90) degrees");
  // gravity-rotation brings gravity on at the Start angle first (the tilt test's deposit).
  if (in.loading == "gravity-rotation") in.steps.ramp_steps = prm.get_integer("Loading/Ramp steps");
  // Displacement control: the crest moves down (gravity-increase) or downslope, towards the toe
  // on the right (gravity-rotation), by a displacement step per step; the load level is found.
  // Arc-length control (biaxial): the platen's motion is the unknown, the step's length the
  // control; the stepper treats that length as its displacement step.
  const std::string control = prm.get("Loading/Control");
  in.arc_length = control == "arc-length";
  in.steps.displacement_control = control != "load";
  if (control == "displacement" && in.biaxial)
    throw prm.invalid("Loading/Control", "a biaxial sample is driven by its platen; "
                                         "displacement control is for slopes (arc-length "
                                         "follows a biaxial sample's snap-back)");
  read_path_control(prm, in.steps);
  if (in.steps.control_point_past_limit && (!in.arc_length || in.biaxial))
    throw prm.invalid("Loading/Past peak control",
                      "displacement past the limit point follows a slope's arc-length path "
                      "(Loading/Control = arc-length; a biaxial sample's platen is its control)");
  // In a biaxial snap-back the axial strain falls back: it is not the load whose drop ends a
  // run.
  if (in.arc_length && in.biaxial) in.steps.peak_drop = 1.0;
  in.component = in.loading == "gravity-rotation" ? 0 : 1;
  in.sense = in.loading == "gravity-rotation" ? 1.0 : -1.0;
  in.pressure = prm.get_double("Loading/Confining pressure") < 0
                    ? in.spec.pressure
                    : prm.get_double("Loading/Confining pressure");
  in.gravity = prm.get_double("Loading/Gravity");
  if (in.geostatic && in.loading != "gravity-increase")
    throw prm.invalid("REV/Preparation stress",
                      "geostatic REVs are for a slope under gravity-increase (the overburden of "
                      "its first gravity factor, Loading/Start)");
  if (in.geostatic && !(in.steps.start > 0))
    throw prm.invalid("Loading/Start", "geostatic REVs need a positive first gravity factor");
  // Geostatic REVs are only near an equilibrium (isotropic, the face's shear not carried): their
  // out-of-balance force at Start is brought on in the ramp's steps.
  if (in.geostatic) in.steps.ramp_steps = prm.get_integer("Loading/Ramp steps");
  in.retry = prm.get_bool("Driving/Retry with perturbation");
  in.newton = read_newton(prm);
  if (in.newton.anderson_depth > 0 && in.steps.displacement_control)
    throw prm.invalid("Solver/Anderson depth",
                      "is for load steps without displacement or arc-length control "
                      "(Loading/Control)");
  in.field_interval = prm.get_integer("Output/Field interval");
  in.checkpoint_interval = prm.get_integer("Output/Checkpoint interval");
  in.rebalance_interval = prm.get_integer("Output/Rebalance interval");
  in.rebalance_threshold = prm.get_double("Output/Rebalance threshold");
  in.updated_lagrangian = prm.get("Driving/Kinematics") == "updated-lagrangian";
  in.degree = static_cast<unsigned>(prm.get_integer("Geometry/Degree"));
  in.gauss = static_cast<unsigned>(prm.get_integer("Geometry/Gauss points"));
  // The base centre is pinned in x; with no node there the sample keeps a rigid x mode and
  // its stiffness matrix is singular (a 1-cell Q1 run "ended" after cuts instead of failing).
  if (in.biaxial && (prm.get_integer("Geometry/Cells x") * in.degree) % 2 != 0)
    throw prm.invalid("Geometry/Cells x",
                      "times Degree must be even, so that a node sits at the base centre");
  return in;
}

} // namespace mesogran::app
