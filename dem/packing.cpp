#include "dem/packing.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include "base/error.hpp"
#include "dem/preparation.hpp"

namespace mesogran::dem {

Box make_cloud(Simulation& sim, const CloudSpec& spec) {
  Grains& g = sim.grains;
  sim.thickness = spec.thickness;
  MESOGRAN_REQUIRE(spec.count > 0, "number of grains must be positive");
  MESOGRAN_REQUIRE(spec.mean_radius > 0, "mean radius must be positive");
  MESOGRAN_REQUIRE(spec.size_ratio >= 1, "size ratio Dmax/Dmin must be >= 1");
  MESOGRAN_REQUIRE(spec.aspect > 0, "box aspect must be positive");
  MESOGRAN_REQUIRE(spec.thickness > 0, "thickness must be positive");
  const double rmin = 2.0 * spec.mean_radius / (1.0 + spec.size_ratio);
  const double rmax = spec.size_ratio * rmin;
  const double site = 2.0 * rmax * (1.0 + spec.gap);
  const long nx =
      std::max(1L, std::lround(std::sqrt(static_cast<double>(spec.count) / spec.aspect)));
  const long ny = (spec.count + nx - 1) / nx;
  std::mt19937_64 rng(spec.seed);
  auto uniform = [&rng]() { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };
  Box box{0.0, static_cast<double>(nx) * site, 0.0, static_cast<double>(ny) * site};
  for (long k = 0; k < spec.count; ++k) {
    const double r = rmin + (rmax - rmin) * uniform();
    const double room = 0.5 * site - r; // jitter that keeps the grain inside its site
    const double cx = (static_cast<double>(k % nx) + 0.5) * site + room * (2 * uniform() - 1);
    const double cy = (static_cast<double>(k / nx) + 0.5) * site + room * (2 * uniform() - 1);
    g.add(cx, cy, r, spec.density, spec.mass_model, spec.thickness);
  }
  return box;
}

Box make_growth_cloud(Simulation& sim, const CloudSpec& spec, double expected_porosity) {
  MESOGRAN_REQUIRE(expected_porosity > 0 && expected_porosity < 1,
                   "expected porosity must lie in (0, 1)");
  const std::size_t first = sim.grains.size();
  const Box box = make_cloud(sim, spec);
  Grains& g = sim.grains;
  double solid = 0;
  for (std::size_t i = first; i < g.size(); ++i)
    solid += M_PI * g.r[i] * g.r[i];
  const double area = (box.x1 - box.x0) * (box.y1 - box.y0);
  const double c = std::min(1.0, std::sqrt(solid / (1.0 - expected_porosity) / area));
  for (std::size_t i = first; i < g.size(); ++i) {
    g.x[i] = box.x0 + c * (g.x[i] - box.x0);
    g.y[i] = box.y0 + c * (g.y[i] - box.y0);
    g.r[i] *= c;
  }
  g.update_masses(spec.density, spec.mass_model, spec.thickness);
  return {box.x0, box.x0 + c * (box.x1 - box.x0), box.y0, box.y0 + c * (box.y1 - box.y0)};
}

void add_box_walls(Simulation& sim, const Box& box, double wall_friction) {
  auto wall = [&](const char* name, int axis, int side, double pos) {
    Wall w;
    w.name = name;
    w.axis = axis;
    w.side = side;
    w.position = pos;
    w.friction = wall_friction;
    sim.walls.push_back(w);
  };
  wall("left", 0, +1, box.x0);
  wall("right", 0, -1, box.x1);
  wall("bottom", 1, +1, box.y0);
  wall("top", 1, -1, box.y1);
}

void make_hex_lattice(Simulation& sim, int nx, int ny, double r, double a, double density,
                      MassModel model) {
  MESOGRAN_REQUIRE(ny % 2 == 0, "hexagonal lattice needs an even number of rows");
  const double row = a * std::sqrt(3.0) / 2.0;
  sim.cell.periodic_x = sim.cell.periodic_y = true;
  sim.cell.h << nx * a, 0.0, 0.0, ny * row;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i)
      sim.grains.add((i + 0.5 * (j % 2) + 0.25) * a, (j + 0.5) * row, r, density, model,
                     sim.thickness);
}

long compress_isotropic(Simulation& sim, double p, double tolerance, double ufb, long max_steps) {
  for (Wall& w : sim.walls) {
    w.control = WallControl::kStress;
    w.target_stress = p;
  }
  long s = 0;
  for (; s < max_steps; ++s) {
    sim.advance(s % 50 == 0);
    if (s % 50 != 0) continue;
    bool ok = sim.unbalanced_force() < ufb;
    for (const Wall& w : sim.walls)
      ok = ok && std::fabs(w.stress - p) < tolerance * p;
    if (ok) break;
  }
  return s;
}

void make_dense_box(Simulation& sim, const CloudSpec& spec, double p) {
  add_box_walls(sim, make_cloud(sim, spec), 0.0);
  sim.law.friction = 0.0;
  sim.local_damping = 0.3;
  sim.initialize();
  for (auto& w : sim.walls)
    w.max_speed = 0.2;
  compress_isotropic(sim, p, 0.01, 1e-3, 200000);
}

void make_periodic_packing(Simulation& sim, const CloudSpec& spec, double p) {
  const Box box = make_cloud(sim, spec);
  sim.cell.periodic_x = sim.cell.periodic_y = true;
  sim.cell.h << box.x1 - box.x0, 0.0, 0.0, box.y1 - box.y0;
  sim.law.friction = 0.0;
  sim.local_damping = 0.5;
  sim.initialize();
  for (long s = 0; s < 400000; ++s) {
    const double pn = 0.5 * sim.stress().trace();
    // Strain-rate feedback on the mean stress, slowing down near the target.
    const double rate = pn < p ? -2.0 * (1.0 - pn / p) : 0.5 * (pn / p - 1.0);
    sim.cell.L = rate * Eigen::Matrix2d::Identity();
    sim.advance(true);
    if (s > 1000 && std::fabs(pn / p - 1) < 0.02 && sim.unbalanced_force() < 1e-3) break;
  }
  sim.cell.L.setZero();
  sim.update_timestep();
}

double start_axial_compression(Simulation& sim, double strain_rate) {
  const int top = sim.wall_index("top"), bottom = sim.wall_index("bottom");
  MESOGRAN_REQUIRE(top >= 0 && bottom >= 0, "axial compression needs walls named top and bottom");
  Wall& b = sim.walls[static_cast<std::size_t>(bottom)];
  Wall& t = sim.walls[static_cast<std::size_t>(top)];
  const double height = sim.extent(1);
  b.control = WallControl::kFixed;
  b.velocity = 0;
  t.control = WallControl::kVelocity;
  t.velocity = -strain_rate * height;
  return height;
}

long grow_radii(Simulation& sim, double density, MassModel model, double p, double tolerance,
                double ufb, long max_steps, double max_rate) {
  PreparationSpec spec;
  spec.pressure = p;
  spec.pressure_tolerance = tolerance;
  spec.unbalanced_tolerance = ufb;
  spec.initial_friction = spec.final_friction = sim.law.friction;
  spec.growth_rate = max_rate;
  spec.density = density;
  spec.mass_model = model;
  spec.max_steps = max_steps;
  PreparationState st = start_preparation(sim, spec);
  while (st.phase == PrepPhase::kGrow && st.steps < max_steps)
    advance_preparation(sim, spec, st);
  for (Wall& w : sim.walls) { // the walls stay where growth left them
    w.control = WallControl::kFixed;
    w.velocity = 0;
  }
  sim.update_timestep();
  sim.reset_energy();
  return st.steps;
}

} // namespace mesogran::dem
