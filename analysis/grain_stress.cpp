#include "analysis/grain_stress.hpp"

#include <cmath>

namespace mesogran::analysis {

std::vector<Eigen::Matrix2d> grain_stress_moments(const dem::Simulation& sim,
                                                  const dem::ContactList& c) {
  std::vector<Eigen::Matrix2d> m(sim.grains.size(), Eigen::Matrix2d::Zero());
  for (std::size_t k = 0; k < c.size(); ++k) {
    // The force of i on j is F; -(force on i) (x) (x_c - x_i) = F (x) a_i n, and for j
    // -F (x) (x_c - x_j) = F (x) a_j n: both positive in compression.
    const Eigen::Vector2d F(c.force_x(k), c.force_y(k)), n(c.nx[k], c.ny[k]);
    m[c.i[k]] += c.ai[k] * F * n.transpose();
    if (c.j[k] >= 0) m[static_cast<std::size_t>(c.j[k])] += c.aj[k] * F * n.transpose();
  }
  return m;
}

StressInvariants invariants(const Eigen::Matrix2d& s) {
  const double sxy = 0.5 * (s(0, 1) + s(1, 0)); // the symmetric part carries the stress state
  const double centre = 0.5 * (s(0, 0) + s(1, 1));
  const double radius = std::sqrt(0.25 * (s(0, 0) - s(1, 1)) * (s(0, 0) - s(1, 1)) + sxy * sxy);
  return {centre, 2.0 * radius};
}

std::vector<LayerStress> layer_stresses(const dem::Simulation& sim,
                                        const std::vector<Eigen::Matrix2d>& moments, double y0,
                                        double y1, double width, int n) {
  std::vector<LayerStress> layers(static_cast<std::size_t>(std::max(n, 0)));
  if (n <= 0 || !(y1 > y0)) return layers;
  const double h = (y1 - y0) / n;
  for (int k = 0; k < n; ++k) {
    layers[static_cast<std::size_t>(k)].y0 = y0 + k * h;
    layers[static_cast<std::size_t>(k)].y1 = y0 + (k + 1) * h;
  }
  const dem::Grains& g = sim.grains;
  for (std::size_t i = 0; i < g.size(); ++i) {
    if (g.blocked[i] == dem::kBlockAll) continue;
    const double f = (g.y[i] - y0) / h;
    if (f < 0 || f >= n) continue;
    LayerStress& L = layers[static_cast<std::size_t>(f)];
    L.sigma += moments[i];
    ++L.grains;
  }
  for (auto& L : layers)
    L.sigma /= width * h * sim.thickness;
  return layers;
}

} // namespace mesogran::analysis
