#include "apps/scenes/common.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "base/error.hpp"

namespace mesogran::app {

using dealii::Patterns::Anything;
using dealii::Patterns::Bool;
using dealii::Patterns::Double;
using dealii::Patterns::Integer;
using dealii::Patterns::Selection;

void declare_sample(dealii::ParameterHandler& ph, const SampleDefaults& d) {
  ph.enter_subsection("Sample");
  ph.declare_entry("Number of grains", d.count, Integer(1), "Grains in the random cloud [-]");
  ph.declare_entry("Mean radius", d.mean_radius, Double(),
                   "Mean grain radius after preparation (radius growth aims at it) [m] (S2: "
                   "4e-3, rbc: 1.5e-2, pbc: 5.4e-3)");
  ph.declare_entry("Size ratio", d.size_ratio, Double(),
                   "Dmax/Dmin, radii uniform in between [-] (S2: 2, rbc/pbc: 1.98)");
  ph.declare_entry("Aspect ratio", d.aspect, Double(),
                   "Box height / width of the initial cloud [-] (S2: 1.5, rbc: 0.14)");
  ph.declare_entry("Density", d.density, Double(),
                   "Grain density [kg/m^3] (S2: 24000, rbc/pbc: 3000)");
  ph.declare_entry("Mass model", "sphere", Selection("sphere|disc"),
                   "sphere: quasi-2D spheres, m = 4/3 pi r^3 rho, J = 2/5 m r^2; disc: m = pi r^2 "
                   "t rho, J = 1/2 m r^2");
  ph.declare_entry("Thickness", d.thickness, Double(),
                   "Out-of-plane thickness for stresses (and disc mass) [m] (S2: 0.04, rbc/pbc: "
                   "one Dmax)");
  ph.declare_entry("Seed", "1", Integer(0), "Random seed of the cloud [-]");
  ph.declare_entry("Grain file", "", Anything(),
                   "Optional CSV of grains x,y,r [m]; replaces the random cloud");
  ph.declare_entry("Overlap tolerance", "0.05", Double(),
                   "Largest initial overlap accepted, fraction of the smaller radius [-]");
  ph.leave_subsection();
}

void declare_contact(dealii::ParameterHandler& ph, const char* wall_friction) {
  ph.enter_subsection("Contact");
  ph.declare_entry("Young modulus", "356e6", Double(),
                   "E in kn = E 2 r1 r2/(r1+r2) (Eq. 2.7), or kn/D (Stiffness reading) [Pa]");
  ph.declare_entry("Stiffness reading", "young", dealii::Patterns::Selection("young|kn_over_D"),
                   "How Young modulus is read: young, E of Eq. 2.7 (kn/D = E/2 for equal "
                   "radii; the small scenes); kn_over_D, the label of Tables 4.1, 5.1, 5.2: "
                   "kn/D = the value, i.e. E = 2 x the value (the thesis scenes: it matches "
                   "S2's peak strain and porosity better, docs/meso.md) [-]");
  ph.declare_entry("Stiffness ratio", "0.42", Double(), "alpha = kt/kn (Eq. 2.10) [-]");
  ph.declare_entry("Friction angle", "35", Double(),
                   "Grain-grain friction angle phi (Eq. 2.16) [deg]");
  ph.declare_entry("Wall friction angle", wall_friction, Double(),
                   "Grain-wall friction angle [deg]");
  ph.declare_entry("Normal damping ratio", "0", Double(),
                   "Viscous normal dashpot, fraction of critical [-] (thesis: 0)");
  ph.declare_entry("Rolling coefficient", "0", Double(),
                   "mu_r of the rolling resistance, |M_r| <= mu_r R_r F_n with R_r = r1 r2/(r1+r2) "
                   "(0: none, the thesis's round grains) [-]");
  ph.declare_entry("Rolling stiffness ratio", "1", Double(),
                   "beta_r in the rolling stiffness k_r = beta_r k_n R_r^2 [-]");
  ph.leave_subsection();
}

void declare_time(dealii::ParameterHandler& ph) {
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

void declare_output(dealii::ParameterHandler& ph) {
  ph.enter_subsection("Output");
  ph.declare_entry("Timeseries interval", "200", Integer(1),
                   "Steps between rows of timeseries.csv [-]");
  ph.declare_entry("Snapshot interval", "20000", Integer(0),
                   "Steps between HDF5 snapshots, 0: phase ends only [-]");
  ph.declare_entry("Checkpoint interval", "100000", Integer(0),
                   "Steps between checkpoints, 0: at the end and on SIGINT only [-]");
  ph.declare_entry("Plots", "true", Bool(), "Draw PNG plots with gnuplot at the end [-]");
  ph.leave_subsection();
}

namespace {
std::string trim_copy(const std::string& s) {
  const auto a = s.find_first_not_of(" \t\r");
  const auto b = s.find_last_not_of(" \t\r");
  return a == std::string::npos ? std::string() : s.substr(a, b - a + 1);
}
} // namespace

void read_grain_file(const std::string& path, double density, dem::MassModel model,
                     double thickness, dem::Grains& g, std::vector<int>& line_of_grain) {
  std::ifstream in(path);
  if (!in) throw InputError("cannot open the grain file", path);
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    line = line.substr(0, line.find('#'));
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const std::string as_written = line;
    for (char& c : line)
      if (c == ',' || c == ';') c = ' ';
    std::istringstream row(line);
    double x, y, r;
    if (!(row >> x >> y >> r)) {
      if (g.size() == 0 && line.find_first_of("xXyYrR") != std::string::npos) {
        // A header must name the columns the reader takes, in its order.
        std::istringstream h(line);
        std::string a, b, c, d;
        h >> a >> b >> c;
        auto low = [](std::string v) {
          for (char& ch : v)
            ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
          return v;
        };
        if (low(a) != "x" || low(b) != "y" || low(c) != "r" || (h >> d))
          throw InputError("the header names the columns '" + trim_copy(as_written) +
                               "'; a grain file has exactly the columns x, y, r",
                           path, n);
        continue;
      }
      throw InputError("expected three numbers x y r", path, n);
    }
    std::string extra;
    if (row >> extra)
      throw InputError("more than three columns ('" + extra +
                           "' after x y r): a grain file has exactly the columns x, y, r",
                       path, n);
    if (!(r > 0) || !std::isfinite(x) || !std::isfinite(y))
      throw InputError("radius must be positive and position finite", path, n, "r");
    g.add(x, y, r, density, model, thickness);
    line_of_grain.push_back(n);
  }
  if (g.size() == 0) throw InputError("no grain in the file", path);
}

dem::Box build_sample(const SceneParameters& prm, dem::Simulation& sim, double expected_porosity) {
  const double density = prm.positive("Sample/Density");
  const double thickness = prm.positive("Sample/Thickness");
  const auto model = mass_model(prm);
  const std::string file = prm.get("Sample/Grain file");
  dem::Box box;
  if (!file.empty()) {
    std::vector<int> lines;
    read_grain_file(file, density, model, thickness, sim.grains, lines);
    sim.thickness = thickness;
    double rmax = 0;
    box = {INFINITY, -INFINITY, INFINITY, -INFINITY};
    for (std::size_t i = 0; i < sim.grains.size(); ++i) {
      const double r = sim.grains.r[i];
      rmax = std::max(rmax, r);
      box.x0 = std::min(box.x0, sim.grains.x[i] - r);
      box.x1 = std::max(box.x1, sim.grains.x[i] + r);
      box.y0 = std::min(box.y0, sim.grains.y[i] - r);
      box.y1 = std::max(box.y1, sim.grains.y[i] + r);
    }
    // Overlaps are checked here to name the file lines of the offending grains.
    dem::Simulation probe;
    probe.grains = sim.grains;
    std::vector<dem::Wall> none;
    dem::NeighborSettings ns{0.0, false};
    dem::build_neighbors(probe.grains, none, probe.cell, probe.pairs, ns);
    const double tol = prm.positive("Sample/Overlap tolerance", true);
    for (std::size_t i = 0; i < probe.grains.size(); ++i)
      for (std::uint32_t k = probe.pairs.start[i]; k < probe.pairs.start[i + 1]; ++k) {
        const std::uint32_t j = probe.pairs.j[k];
        const double d = std::hypot(probe.grains.x[j] - probe.grains.x[i],
                                    probe.grains.y[j] - probe.grains.y[i]);
        const double delta = probe.grains.r[i] + probe.grains.r[j] - d;
        if (delta > tol * std::min(probe.grains.r[i], probe.grains.r[j]))
          throw InputError("grains on lines " + std::to_string(lines[i]) + " and " +
                               std::to_string(lines[j]) + " overlap by " + std::to_string(delta) +
                               " m (tolerance " + std::to_string(tol) + " of the smaller radius)",
                           file, lines[j], "Grain file");
      }
    if (!(box.x1 - box.x0 > 0 && box.y1 - box.y0 > 0))
      throw prm.invalid("Sample/Grain file", "the grains span a zero-size box");
    if (sim.grains.size() < kMinGrains)
      throw InputError("the file has " + std::to_string(sim.grains.size()) +
                           " grains; a sample needs at least " + std::to_string(kMinGrains),
                       file, 0, "Grain file");
    // A grain far from the others (a typo in a coordinate) makes a box the packing cannot fill.
    double solid = 0;
    for (double r : sim.grains.r)
      solid += M_PI * r * r;
    const double fill = solid / ((box.x1 - box.x0) * (box.y1 - box.y0));
    if (fill < kMinFill) {
      std::vector<double> xs(sim.grains.x), ys(sim.grains.y);
      std::nth_element(xs.begin(), xs.begin() + xs.size() / 2, xs.end());
      std::nth_element(ys.begin(), ys.begin() + ys.size() / 2, ys.end());
      const double mx = xs[xs.size() / 2], my = ys[ys.size() / 2];
      std::size_t far = 0;
      for (std::size_t i = 1; i < sim.grains.size(); ++i)
        if (std::hypot(sim.grains.x[i] - mx, sim.grains.y[i] - my) >
            std::hypot(sim.grains.x[far] - mx, sim.grains.y[far] - my))
          far = i;
      throw InputError("the grains fill " + std::to_string(100 * fill) +
                           " % of their bounding box (below " + std::to_string(100 * kMinFill) +
                           " %): the grain on line " + std::to_string(lines[far]) +
                           " lies far from the others",
                       file, lines[far], "Grain file");
    }
  } else {
    dem::CloudSpec spec;
    spec.count = prm.get_integer("Sample/Number of grains");
    if (spec.count < static_cast<long>(kMinGrains))
      throw prm.invalid("Sample/Number of grains",
                        "a sample needs at least " + std::to_string(kMinGrains) + " grains");
    if (spec.count > 50'000'000)
      throw prm.invalid("Sample/Number of grains",
                        "above 50 million grains (about 10 GB): not a sample this program runs");
    spec.mean_radius = prm.positive("Sample/Mean radius");
    spec.size_ratio = prm.get_double("Sample/Size ratio");
    if (spec.size_ratio < 1) throw prm.invalid("Sample/Size ratio", "must be >= 1");
    spec.aspect = prm.positive("Sample/Aspect ratio");
    spec.density = density;
    spec.mass_model = model;
    spec.thickness = thickness;
    spec.seed = static_cast<std::uint64_t>(prm.get_integer("Sample/Seed"));
    box = expected_porosity > 0 ? dem::make_growth_cloud(sim, spec, expected_porosity)
                                : dem::make_cloud(sim, spec);
  }
  dem::add_box_walls(sim, box, 0.0);
  return box;
}

dem::MassModel mass_model(const SceneParameters& prm) {
  return prm.get("Sample/Mass model") == "disc" ? dem::MassModel::kDisc : dem::MassModel::kSphere;
}

void apply_contact(const SceneParameters& prm, dem::Simulation& sim) {
  const double deg = M_PI / 180.0;
  // Table 4.1 writes kn/D = 356 MPa; Eq. 2.7 takes E: the two readings differ by 2.
  const double factor = prm.get("Contact/Stiffness reading") == "kn_over_D" ? 2.0 : 1.0;
  sim.law.normal.young = factor * prm.positive("Contact/Young modulus");
  sim.law.tangential.stiffness_ratio = prm.positive("Contact/Stiffness ratio", true);
  const double phi = prm.positive("Contact/Friction angle", true),
               phiw = prm.positive("Contact/Wall friction angle", true);
  if (phi >= 90) throw prm.invalid("Contact/Friction angle", "must be below 90 degrees");
  if (phiw >= 90) throw prm.invalid("Contact/Wall friction angle", "must be below 90 degrees");
  sim.law.friction = std::tan(phi * deg);
  for (auto& w : sim.walls)
    w.friction = std::tan(phiw * deg);
  sim.law.damping.ratio = prm.positive("Contact/Normal damping ratio", true);
  sim.law.rolling.coefficient = prm.positive("Contact/Rolling coefficient", true);
  sim.law.rolling.stiffness_ratio = prm.positive("Contact/Rolling stiffness ratio");
}

void apply_time(const SceneParameters& prm, dem::Simulation& sim) {
  sim.timestep.fraction = prm.positive("Time/Timestep fraction");
  sim.timestep.allow_unstable = prm.get_bool("Time/Allow unstable");
  if (sim.timestep.fraction > 1 && !sim.timestep.allow_unstable)
    throw prm.invalid("Time/Timestep fraction",
                      "above 1 exceeds the stable limit; set 'Allow unstable' to study it");
  sim.timestep.update_interval = prm.get_integer("Time/Timestep update interval");
  sim.local_damping = prm.positive("Time/Local damping", true);
  if (sim.local_damping >= 1) throw prm.invalid("Time/Local damping", "must be below 1");
  double rmin = INFINITY;
  for (double r : sim.grains.r)
    rmin = std::min(rmin, r);
  sim.neighbor.skin = prm.positive("Time/Skin") * rmin;
}

} // namespace mesogran::app
