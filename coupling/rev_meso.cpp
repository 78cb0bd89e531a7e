#include "coupling/rev_meso.hpp"

#include <numeric>

#include "analysis/bursts.hpp"
#include "analysis/domain_stats.hpp"
#include "dem/contacts.hpp"

namespace mesogran::coupling {

analysis::MesoState rev_meso_state(const Rev& rev) {
  return analysis::meso_state(rev.sim, dem::active_contacts(rev.sim), 0.0);
}

RevMeso rev_meso(const analysis::MesoState& start, double kinetic_start, const Rev& now,
                 const MesoSettings& s) {
  RevMeso r;
  const dem::ContactList contacts = dem::active_contacts(now.sim);
  const analysis::MesoIncrement inc = analysis::meso_increment(start, now.sim, contacts);
  const analysis::LoopMeasures& m = start.m; // updated Lagrangian: the loops of the start
  const analysis::Domain all = analysis::Domain::all();
  r.w2_grain = analysis::weighted_mean(inc.w2_grain, m.area, m, all);
  r.w2_weber = analysis::weighted_mean(inc.w2_weber_part, m.area, m, all);
  r.w2_weber_struct = analysis::weighted_mean(inc.w2_weber, m.v_struct, m, all);
  double neg = 0, area = 0;
  for (std::size_t l = 0; l < m.size(); ++l) {
    area += m.area[l];
    if (inc.w2_grain[l] <= 0) neg += m.area[l];
  }
  r.negative_grain = area > 0 ? neg / area : 0.0;
  r.w2_cell = inc.w2_macro;

  const analysis::MesoState end = analysis::meso_state(now.sim, contacts, 0.0);
  r.loops = static_cast<long>(end.loops.loops.size());
  r.rattlers = end.loops.rattlers;
  for (int k = 0; k < 4; ++k)
    r.loop_fraction[static_cast<std::size_t>(k)] =
        r.loops > 0 ? static_cast<double>(end.loops.count[k]) / static_cast<double>(r.loops) : 0;

  const std::vector<double> ek = analysis::grain_kinetic_energies(now.sim.grains);
  r.kinetic = std::accumulate(ek.begin(), ek.end(), 0.0); // = now.kinetic_energy()
  r.kinetic_start = kinetic_start;
  const double mean = ek.empty() ? 0.0 : r.kinetic / static_cast<double>(ek.size());
  if (mean > 0) {
    const auto clusters = analysis::burst_clusters(now.sim, ek, s.burst_threshold * mean,
                                                   s.burst_gap, s.burst_min_grains);
    r.bursts = static_cast<long>(clusters.size());
    for (const auto& c : clusters)
      r.burst_grains += static_cast<long>(c.grains.size());
  }
  return r;
}

} // namespace mesogran::coupling
