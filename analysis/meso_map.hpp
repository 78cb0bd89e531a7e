// Maps of a loading interval [t_i, t_f] over the loops of the state at t_i (thesis §4.1.2,
// Figs. 4.1 and 4.2): the mean deviatoric meso-strain rate (4.1) and the mean kinetic
// meso-energy (4.2).
#pragma once

#include <vector>

#include "analysis/meso.hpp"

namespace mesogran::analysis {

// Per vertex of a's loops, the weight |V_p n Omega_l| / |Omega_l| of (4.2): the grain's share
// of the loop (its vertex angle over 2 pi) times its area, over the loop's area; 0 at walls.
// sim: the state a was measured on (its radii).
std::vector<double> map_weights(const MesoState& a, const dem::Simulation& sim);

// Adds each grain's kinetic energy (3.9, indexed as sim's grains) to sum, indexed by grain id.
void add_kinetic_by_id(const dem::Simulation& sim, const std::vector<double>& ek,
                       std::vector<double>& sum);

struct IntervalMap {
  std::vector<double> deviatoric_rate; // (4.1): deviator of the meso-strain (3.26) over |dload|
  std::vector<double> kinetic;         // (4.2): sum of weight <E_c^p> over the loop's grains, J
};
// The maps of the interval from a to end over a loading change dload, with the weights of
// map_weights and the kinetic energies summed by id over n snapshots.
IntervalMap interval_map(const MesoState& a, const dem::Simulation& end, double dload,
                         const std::vector<double>& weight, const std::vector<double>& ek_sum,
                         long n);

} // namespace mesogran::analysis
