#include "apps/scenes/sections.hpp"

#include <cmath>
#include <limits>

#include "base/error.hpp"

namespace mesogran::app {

using dealii::Patterns::Anything;
using dealii::Patterns::Bool;
using dealii::Patterns::Double;
using dealii::Patterns::Integer;
using dealii::Patterns::Selection;

namespace {
constexpr double kDeg = M_PI / 180.0;
} // namespace

void GrainSection::declare(dealii::ParameterHandler& ph, const Defaults& d) {
  ph.declare_entry("Number of grains", d.count, Integer(1), "Grains in the random cloud [-]");
  ph.declare_entry("Mean radius", d.mean_radius, Double(),
                   "Mean grain radius after preparation (radius growth aims at it) [m] (S2: "
                   "4e-3, rbc: 1.5e-2, pbc: 5.4e-3)");
  ph.declare_entry("Size ratio", d.size_ratio, Double(),
                   "Dmax/Dmin, radii uniform in between [-] (S2: 2, rbc/pbc: 1.98)");
  ph.declare_entry("Density", d.density, Double(),
                   "Grain density [kg/m^3] (S2: 24000, rbc/pbc: 3000)");
  ph.declare_entry("Mass model", d.mass_model, Selection("sphere|disc"),
                   "sphere: quasi-2D spheres, m = 4/3 pi r^3 rho, J = 2/5 m r^2; disc: m = pi r^2 "
                   "t rho, J = 1/2 m r^2");
  ph.declare_entry("Thickness", d.thickness, Double(),
                   "Out-of-plane thickness for stresses (and disc mass) [m] (S2: 0.04, rbc/pbc: "
                   "one Dmax)");
  ph.declare_entry("Seed", "1", Integer(0), "Random seed of the cloud [-]");
}

GrainSection GrainSection::parse(const SceneParameters& prm, const std::string& section,
                                 bool cloud) {
  const std::string s = section + "/";
  GrainSection g;
  g.density = prm.positive(s + "Density");
  g.thickness = prm.positive(s + "Thickness");
  g.mass_model =
      prm.get(s + "Mass model") == "disc" ? dem::MassModel::kDisc : dem::MassModel::kSphere;
  g.count = prm.get_integer(s + "Number of grains");
  if (cloud) {
    if (g.count < static_cast<long>(kMinGrains))
      throw prm.invalid(s + "Number of grains",
                        "a sample needs at least " + std::to_string(kMinGrains) + " grains");
    if (g.count > 50'000'000)
      throw prm.invalid(s + "Number of grains",
                        "above 50 million grains (about 10 GB): not a sample this program runs");
    g.mean_radius = prm.positive(s + "Mean radius");
    g.size_ratio = prm.get_double(s + "Size ratio");
    if (g.size_ratio < 1) throw prm.invalid(s + "Size ratio", "must be >= 1");
  }
  g.seed = static_cast<std::uint64_t>(prm.get_integer(s + "Seed"));
  return g;
}

void ContactSection::declare(dealii::ParameterHandler& ph, const Defaults& d) {
  ph.declare_entry("Young modulus", d.young, Double(),
                   "E in kn = E 2 r1 r2/(r1+r2) (Eq. 2.7), or kn/D (Stiffness reading) [Pa]");
  ph.declare_entry("Stiffness reading", "young", Selection("young|kn_over_D"),
                   "How Young modulus is read: young, E of Eq. 2.7 (kn/D = E/2 for equal "
                   "radii; the small scenes); kn_over_D, the label of Tables 4.1, 5.1, 5.2: "
                   "kn/D = the value, i.e. E = 2 x the value (the thesis scenes: it matches "
                   "S2's peak strain and porosity better, docs/meso.md) [-]");
  ph.declare_entry("Stiffness ratio", d.stiffness_ratio, Double(), "alpha = kt/kn (Eq. 2.10) [-]");
  ph.declare_entry("Friction angle", d.friction_angle, Double(),
                   "Grain-grain friction angle phi (Eq. 2.16) [deg]");
  if (d.wall_friction_angle)
    ph.declare_entry("Wall friction angle", d.wall_friction_angle, Double(),
                     "Grain-wall friction angle [deg]");
  if (d.dashpot)
    ph.declare_entry("Normal damping ratio", "0", Double(),
                     "Viscous normal dashpot, fraction of critical [-] (thesis: 0)");
  ph.declare_entry("Rolling coefficient", "0", Double(),
                   "mu_r of the rolling resistance, |M_r| <= mu_r R_r F_n with R_r = r1 r2/(r1+r2) "
                   "(0: none, the thesis's round grains) [-]");
  ph.declare_entry("Rolling stiffness ratio", "1", Double(),
                   "beta_r in the rolling stiffness k_r = beta_r k_n R_r^2 [-]");
}

ContactSection ContactSection::parse(const SceneParameters& prm, const std::string& section,
                                     const Defaults& d) {
  const std::string s = section + "/";
  ContactSection c;
  // Table 4.1 writes kn/D = 356 MPa; Eq. 2.7 takes E: the two readings differ by 2.
  const double factor = prm.get(s + "Stiffness reading") == "kn_over_D" ? 2.0 : 1.0;
  c.young = factor * prm.positive(s + "Young modulus");
  c.stiffness_ratio = prm.positive(s + "Stiffness ratio", true);
  c.friction_angle = prm.positive(s + "Friction angle", true);
  if (d.wall_friction_angle) c.wall_friction_angle = prm.positive(s + "Wall friction angle", true);
  if (c.friction_angle >= 90) throw prm.invalid(s + "Friction angle", "must be below 90 degrees");
  if (c.wall_friction_angle >= 90)
    throw prm.invalid(s + "Wall friction angle", "must be below 90 degrees");
  if (d.dashpot) c.normal_damping_ratio = prm.positive(s + "Normal damping ratio", true);
  c.rolling_coefficient = prm.positive(s + "Rolling coefficient", true);
  c.rolling_stiffness_ratio = prm.positive(s + "Rolling stiffness ratio");
  return c;
}

double ContactSection::friction() const {
  return std::tan(friction_angle * kDeg);
}
double ContactSection::wall_friction() const {
  return std::tan(wall_friction_angle * kDeg);
}

void ContactSection::apply(dem::Simulation& sim) const {
  sim.law.normal.young = young;
  sim.law.tangential.stiffness_ratio = stiffness_ratio;
  sim.law.friction = friction();
  for (auto& w : sim.walls)
    w.friction = wall_friction();
  sim.law.damping.ratio = normal_damping_ratio;
  sim.law.rolling.coefficient = rolling_coefficient;
  sim.law.rolling.stiffness_ratio = rolling_stiffness_ratio;
}

void TimeSection::declare(dealii::ParameterHandler& ph) {
  ph.enter_subsection("Time");
  ph.declare_entry("Timestep fraction", "0.5", Double(),
                   "dt = fraction x critical time step (Eqs. 2.26-2.28) [-]");
  ph.declare_entry("Allow unstable", "false", Bool(),
                   "Accept a fraction above 1 (stability studies; blow-up is then detected) [-]");
  ph.declare_entry("Timestep update interval", "100", Integer(0),
                   "Steps between re-evaluations of the critical time step [-]");
  ph.declare_entry("Local damping", "0.05", Double(),
                   "Cundall non-viscous damping lambda_d (Eq. 2.29) [-]");
  ph.declare_entry("Skin", "0.2", Double(), "Verlet skin, fraction of the smallest radius [-]");
  ph.leave_subsection();
}

TimeSection TimeSection::parse(const SceneParameters& prm) {
  TimeSection t;
  t.fraction = prm.positive("Time/Timestep fraction");
  t.allow_unstable = prm.get_bool("Time/Allow unstable");
  if (t.fraction > 1 && !t.allow_unstable)
    throw prm.invalid("Time/Timestep fraction",
                      "above 1 exceeds the stable limit; set 'Allow unstable' to study it");
  t.update_interval = prm.get_integer("Time/Timestep update interval");
  t.local_damping = prm.positive("Time/Local damping", true);
  if (t.local_damping >= 1) throw prm.invalid("Time/Local damping", "must be below 1");
  t.skin = prm.positive("Time/Skin");
  return t;
}

void TimeSection::apply(dem::Simulation& sim) const {
  sim.timestep.fraction = fraction;
  sim.timestep.allow_unstable = allow_unstable;
  sim.timestep.update_interval = update_interval;
  sim.local_damping = local_damping;
  double rmin = std::numeric_limits<double>::infinity();
  for (double r : sim.grains.r)
    rmin = std::min(rmin, r);
  sim.neighbor.skin = skin * rmin;
}

void BurstSection::declare(dealii::ParameterHandler& ph, const Defaults& d) {
  ph.declare_entry("Burst threshold", d.threshold, Double(0),
                   "k: a grain is in a burst when its kinetic energy exceeds k x reference "
                   "(thesis: 5 in the biaxial, §4.1.4; 1 in the tilt, §5.4.2; an REV: its mean "
                   "grain kinetic energy) [-]");
  ph.declare_entry("Burst min grains", d.min_grains, Integer(1), "Smallest cluster tracked [-]");
  ph.declare_entry("Burst gap", "0.1", Double(0),
                   "Burst grains are neighbours when their gap is below this fraction of the "
                   "sum of their radii [-]");
}

BurstSection BurstSection::parse(const SceneParameters& prm, const std::string& section) {
  const std::string s = section + "/";
  BurstSection b;
  b.threshold = prm.positive(s + "Burst threshold");
  b.min_grains = static_cast<int>(prm.get_integer(s + "Burst min grains"));
  b.gap = prm.get_double(s + "Burst gap");
  return b;
}

void SampleSection::declare(dealii::ParameterHandler& ph, const Defaults& d) {
  ph.enter_subsection("Sample");
  GrainSection::declare(ph, d);
  ph.declare_entry("Aspect ratio", d.aspect, Double(),
                   "Box height / width of the initial cloud [-] (S2: 1.5, rbc: 0.14)");
  ph.declare_entry("Grain file", "", Anything(),
                   "Optional CSV of grains x,y,r [m]; replaces the random cloud");
  ph.declare_entry("Overlap tolerance", "0.05", Double(),
                   "Largest initial overlap accepted, fraction of the smaller radius [-]");
  ph.leave_subsection();
}

SampleSection SampleSection::parse(const SceneParameters& prm) {
  SampleSection s;
  s.grain_file = prm.get("Sample/Grain file");
  s.grains = GrainSection::parse(prm, "Sample", s.grain_file.empty());
  if (s.grain_file.empty()) s.aspect = prm.positive("Sample/Aspect ratio");
  s.overlap_tolerance = prm.positive("Sample/Overlap tolerance", true);
  return s;
}

DemSections DemSections::parse(const SceneParameters& prm) {
  DemSections d;
  d.sample = SampleSection::parse(prm);
  d.contact = ContactSection::parse(prm, "Contact");
  d.time = TimeSection::parse(prm);
  return d;
}

} // namespace mesogran::app
