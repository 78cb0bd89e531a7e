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
  // The model's own evaluation at the current state: k_n from the harmonic radius the kernel
  // uses, F_t from the stored displacement, and the dashpot of the current velocities.
  const ContactModel& model = sim.law;
  const bool damped = model.damping.active();
  const Eigen::Matrix2d& L = sim.cell.L;
  const bool periodic = sim.cell.any_periodic();
  for (std::size_t i = 0; i + 1 < pl.start.size(); ++i)
    for (std::uint32_t k = pl.start[i]; k < pl.start[i + 1]; ++k) {
      const std::uint32_t j = pl.j[k];
      const Eigen::Vector2d b = branch_vector(g, pl, sim.cell, i, k);
      const double d = b.norm(), delta = g.r[i] + g.r[j] - d;
      if (delta <= 0) continue;
      const double kn = model.normal.stiffness(pl.harmonic[k]); // (2.7)
      const double kt = model.tangential.stiffness(kn);
      const double nx = b.x() / d, ny = b.y() / d;
      double fn = LinearNormal::force(kn, delta);
      if (damped) {
        Eigen::Vector2d dv(g.vx[j] - g.vx[i], g.vy[j] - g.vy[i]);
        if (periodic) dv += L * b;
        const double meff = g.m[i] * g.m[j] / (g.m[i] + g.m[j]);
        fn = std::max(0.0, fn + model.damping.force(kn, meff, -(dv.x() * nx + dv.y() * ny)));
      }
      push(static_cast<std::uint32_t>(i), static_cast<std::int32_t>(j), fn,
           CoulombTangential::force(kt, pl.ut[k]), nx, ny, g.r[i] - 0.5 * delta,
           g.r[j] - 0.5 * delta, kn, kt, pl.slip[k]);
    }
  for (std::size_t w = 0; w < sim.walls.size(); ++w) {
    const Wall& wall = sim.walls[w];
    const double s = wall.side;
    const std::vector<double>& pos = wall.axis == 0 ? g.x : g.y;
    const double nx = wall.axis == 0 ? -s : 0.0, ny = wall.axis == 1 ? -s : 0.0;
    for (std::size_t q = 0; q < wall.candidates.size(); ++q) {
      const std::uint32_t i = wall.candidates[q];
      const double delta = g.r[i] - s * (pos[i] - wall.position);
      if (delta <= 0) continue;
      const double kn = model.normal.stiffness(LinearNormal::wall_harmonic(g.r[i]));
      const double kt = model.tangential.stiffness(kn);
      double fn = LinearNormal::force(kn, delta);
      if (damped) {
        const double vw = wall.velocity;
        const double vn = (g.vx[i] - (wall.axis == 0 ? vw : 0.0)) * nx +
                          (g.vy[i] - (wall.axis == 1 ? vw : 0.0)) * ny;
        fn = std::max(0.0, fn + model.damping.force(kn, g.m[i], vn));
      }
      push(i, -1 - static_cast<std::int32_t>(w), fn, CoulombTangential::force(kt, wall.ut[q]), nx,
           ny, g.r[i] - 0.5 * delta, 0.0, kn, kt, wall.slip[q]);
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
