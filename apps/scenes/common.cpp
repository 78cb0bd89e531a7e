#include "apps/scenes/common.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "base/error.hpp"

namespace mesogran::app {

using dealii::Patterns::Bool;
using dealii::Patterns::Integer;

void declare_dem_sections(dealii::ParameterHandler& ph, const SampleSection::Defaults& sample,
                          const char* wall_friction) {
  SampleSection::declare(ph, sample);
  ContactSection::Defaults contact;
  contact.wall_friction_angle = wall_friction;
  ph.enter_subsection("Contact");
  ContactSection::declare(ph, contact);
  ph.leave_subsection();
  TimeSection::declare(ph);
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

void put_state_columns(io::Row& r, const dem::Simulation& sim) {
  const auto& e = sim.energy;
  r["step"] = static_cast<double>(sim.step);
  r["time"] = sim.time;
  r["kinetic_energy"] = e.kinetic;
  r["elastic_energy"] = e.elastic;
  r["plastic_dissipation"] = e.plastic;
  r["damping_dissipation"] = e.damping;
  r["external_work"] = e.external_work();
  r["energy_residual"] = e.residual();
  r["unbalanced_force"] = sim.unbalanced_force();
  r["n_contacts"] = static_cast<double>(sim.forces.contacts + sim.forces.wall_contacts);
  r["coordination"] = sim.coordination();
}

dem::Box build_sample(const SampleSection& sample, dem::Simulation& sim, double expected_porosity) {
  const GrainSection& g = sample.grains;
  const double density = g.density, thickness = g.thickness;
  const auto model = g.mass_model;
  const std::string& file = sample.grain_file;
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
    const double tol = sample.overlap_tolerance;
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
      throw InputError("the grains span a zero-size box", file, 0, "Grain file");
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
    spec.count = g.count;
    spec.mean_radius = g.mean_radius;
    spec.size_ratio = g.size_ratio;
    spec.aspect = sample.aspect;
    spec.density = density;
    spec.mass_model = model;
    spec.thickness = thickness;
    spec.seed = g.seed;
    box = expected_porosity > 0 ? dem::make_growth_cloud(sim, spec, expected_porosity)
                                : dem::make_cloud(sim, spec);
  }
  dem::add_box_walls(sim, box, 0.0);
  return box;
}

} // namespace mesogran::app
