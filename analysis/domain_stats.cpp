#include "analysis/domain_stats.hpp"

#include <algorithm>
#include <cmath>

namespace mesogran::analysis {

double weighted_porosity(const LoopMeasures& m, const Domain& d, bool effective) {
  double num = 0, den = 0;
  for (std::size_t l = 0; l < m.size(); ++l)
    if (d.contains(m.centroid[l])) {
      num += (effective ? m.porosity_eff[l] : m.porosity_real[l]) * m.area[l];
      den += m.area[l];
    }
  return den > 0 ? num / den : 0.0;
}

double weighted_mean(const std::vector<double>& value, const std::vector<double>& weight,
                     const LoopMeasures& m, const Domain& d) {
  double num = 0, den = 0;
  for (std::size_t l = 0; l < m.size(); ++l)
    if (d.contains(m.centroid[l])) {
      num += weight[l] * value[l];
      den += weight[l];
    }
  return den > 0 ? num / den : 0.0;
}

std::array<double, 5> loop_density(const LoopSet& loops, const LoopMeasures& m, const Domain& d) {
  std::array<double, 5> count{};
  double area = 0;
  for (std::size_t l = 0; l < m.size(); ++l)
    if (d.contains(m.centroid[l])) {
      count[static_cast<std::size_t>(std::clamp(loops.loops[l].order, 3, 6) - 3)] += 1;
      count[4] += 1;
      area += m.area[l];
    }
  for (double& c : count)
    c = area > 0 ? c / area : 0.0;
  return count;
}

SlidingIndices sliding_indices(const dem::Simulation& sim, const dem::ContactList& c) {
  SlidingIndices out;
  for (std::size_t k = 0; k < c.size(); ++k) {
    const double mu =
        c.j[k] >= 0 ? sim.law.friction : sim.walls[static_cast<std::size_t>(-1 - c.j[k])].friction;
    if (mu <= 0 || c.fn[k] <= 0) continue;
    const std::size_t i = c.i[k];
    out.point.emplace_back(sim.grains.x[i] + c.ai[k] * c.nx[k],
                           sim.grains.y[i] + c.ai[k] * c.ny[k]);
    out.value.push_back(std::fabs(c.ft[k]) / (mu * c.fn[k])); // (2.31)
    out.contact.push_back(k);
  }
  return out;
}

std::vector<double> sliding_index_pdf(const dem::Simulation& sim, const dem::ContactList& c,
                                      const Domain& d, int bins) {
  const SlidingIndices s = sliding_indices(sim, c);
  std::vector<double> h(static_cast<std::size_t>(bins), 0.0);
  double total = 0;
  for (std::size_t k = 0; k < s.value.size(); ++k) {
    if (!d.contains(s.point[k])) continue;
    h[static_cast<std::size_t>(std::clamp(static_cast<int>(s.value[k] * bins), 0, bins - 1))] += 1;
    total += 1;
  }
  for (double& v : h)
    v = total > 0 ? v * bins / total : 0.0;
  return h;
}

} // namespace mesogran::analysis
