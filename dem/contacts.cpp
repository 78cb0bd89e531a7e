#include "dem/contacts.hpp"

#include <algorithm>
#include <cmath>

namespace mesogran::dem {

ContactList active_contacts(const Simulation& sim) {
  ContactList c;
  const Grains& g = sim.grains;
  const PairList& pl = sim.pairs;
  const auto push = [&c](std::uint32_t i, std::int32_t j, double fn, double ft, double nx,
                         double ny, double ai, double aj, double kn, double kt, double slip) {
    c.i.push_back(i);
    c.j.push_back(j);
    c.fn.push_back(fn);
    c.ft.push_back(ft);
    c.nx.push_back(nx);
    c.ny.push_back(ny);
    c.ai.push_back(ai);
    c.aj.push_back(aj);
    c.kn.push_back(kn);
    c.kt.push_back(kt);
    c.slip.push_back(slip);
  };
  // Bound: every neighbour pair and wall candidate touching (growing 11 arrays by doubling
  // cost more than the whole pass).
  std::size_t bound = pl.j.size();
  for (const Wall& wall : sim.walls)
    bound += wall.candidates.size();
  for (auto* v : {&c.fn, &c.ft, &c.nx, &c.ny, &c.ai, &c.aj, &c.kn, &c.kt, &c.slip})
    v->reserve(bound);
  c.i.reserve(bound);
  c.j.reserve(bound);
  for (std::size_t i = 0; i + 1 < pl.start.size(); ++i)
    for (std::uint32_t k = pl.start[i]; k < pl.start[i + 1]; ++k) {
      const std::uint32_t j = pl.j[k];
      const Eigen::Vector2d b = branch_vector(g, pl, sim.cell, i, k);
      const double d = b.norm(), delta = g.r[i] + g.r[j] - d;
      if (delta <= 0) continue;
      const double kn = sim.law.normal.stiffness(g.r[i], g.r[j]);
      const double kt = sim.law.tangential.stiffness(kn);
      push(static_cast<std::uint32_t>(i), static_cast<std::int32_t>(j), kn * delta, -kt * pl.ut[k],
           b.x() / d, b.y() / d, g.r[i] - 0.5 * delta, g.r[j] - 0.5 * delta, kn, kt, pl.slip[k]);
    }
  for (std::size_t w = 0; w < sim.walls.size(); ++w) {
    const Wall& wall = sim.walls[w];
    const double s = wall.side;
    const std::vector<double>& pos = wall.axis == 0 ? g.x : g.y;
    for (std::size_t q = 0; q < wall.candidates.size(); ++q) {
      const std::uint32_t i = wall.candidates[q];
      const double delta = g.r[i] - s * (pos[i] - wall.position);
      if (delta <= 0) continue;
      const double kn = sim.law.normal.wall_stiffness(g.r[i]);
      const double kt = sim.law.tangential.stiffness(kn);
      push(i, -1 - static_cast<std::int32_t>(w), kn * delta, -kt * wall.ut[q],
           wall.axis == 0 ? -s : 0.0, wall.axis == 1 ? -s : 0.0, g.r[i] - 0.5 * delta, 0.0, kn, kt,
           wall.slip[q]);
    }
  }
  return c;
}

void reset_slip(Simulation& sim) {
  std::fill(sim.pairs.slip.begin(), sim.pairs.slip.end(), 0.0);
  for (Wall& w : sim.walls)
    std::fill(w.slip.begin(), w.slip.end(), 0.0);
  sim.slip_released = 0;
}

} // namespace mesogran::dem
