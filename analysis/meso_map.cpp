#include "analysis/meso_map.hpp"

#include <cmath>
#include <numbers>

namespace mesogran::analysis {

std::vector<double> map_weights(const MesoState& a, const dem::Simulation& sim) {
  const LoopSet& L = a.loops;
  std::vector<double> w(L.vx.size(), 0.0);
  for (std::size_t l = 0; l < L.loops.size(); ++l)
    for (std::size_t v = L.vertex_first[l]; v < L.vertex_first[l + 1]; ++v)
      if (const std::int32_t gi = L.vgrain[v]; gi >= 0) {
        const double r = sim.grains.r[static_cast<std::size_t>(gi)];
        w[v] = a.m.share[v] * std::numbers::pi * r * r / a.m.area[l];
      }
  return w;
}

void add_kinetic_by_id(const dem::Simulation& sim, const std::vector<double>& ek,
                       std::vector<double>& sum) {
  for (std::size_t i = 0; i < sim.grains.size(); ++i) {
    const auto id = static_cast<std::size_t>(sim.grains.id[i]);
    if (id >= sum.size()) sum.resize(id + 1, 0.0);
    sum[id] += ek[i];
  }
}

IntervalMap interval_map(const MesoState& a, const dem::Simulation& end, double dload,
                         const std::vector<double>& weight, const std::vector<double>& ek_sum,
                         long n) {
  const LoopSet& L = a.loops;
  const std::size_t nl = L.loops.size();
  const std::vector<Tensor2> eps = meso_strain(a, end); // (3.26) over t_f - t_i
  IntervalMap out{std::vector<double>(nl), std::vector<double>(nl, 0.0)};
  for (std::size_t l = 0; l < nl; ++l) {
    out.deviatoric_rate[l] = dload != 0 ? deviator(eps[l]) / std::fabs(dload) : NAN; // (4.1)
    for (std::size_t v = L.vertex_first[l]; v < L.vertex_first[l + 1]; ++v)          // (4.2)
      if (const std::int32_t gi = L.vgrain[v]; gi >= 0 && n > 0) {
        const auto id = static_cast<std::size_t>(a.index_id[static_cast<std::size_t>(gi)]);
        if (id < ek_sum.size()) out.kinetic[l] += weight[v] * ek_sum[id] / static_cast<double>(n);
      }
  }
  return out;
}

} // namespace mesogran::analysis
