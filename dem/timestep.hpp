// Critical time step of the explicit scheme (thesis §2.2.3).
#pragma once

#include <vector>

#include "dem/cell.hpp"
#include "dem/contact/model.hpp"
#include "dem/grains.hpp"
#include "dem/neighbor_list.hpp"
#include "dem/walls.hpp"

namespace mesogran::dem {

// P-wave estimate (2.28): min_i sqrt(m_i / (2 E r_i)); the bound used before contacts exist.
double pwave_timestep(const Grains& g, const LinearNormal& normal);

// dt_cr = 2 / w_max (2.26) with w_max^2 bounded by Gershgorin's theorem on the mass-normalised
// stiffness of the current contacts (translations and rotations): a rigorous form of (2.27).
// Returns +infinity when there is no contact. Summed in the fixed row blocks of the force pass
// (row_blocks), shared among threads: the same value for any thread count.
double gershgorin_timestep(const Grains& g, const PairList& pairs, const std::vector<Wall>& walls,
                           const ContactModel& law, const Cell& cell, int threads = 1);

// Exact 2 / w_max of the linearised current contacts (all springs elastic), from the eigenvalues
// of the dense M^-1/2 K M^-1/2: O(n^3), for verification of small systems only.
double exact_critical_timestep(const Grains& g, const PairList& pairs,
                               const std::vector<Wall>& walls, const ContactModel& law,
                               const Cell& cell);

// The critical step used: the smaller of the two estimates.
double critical_timestep(const Grains& g, const PairList& pairs, const std::vector<Wall>& walls,
                         const ContactModel& law, const Cell& cell, int threads = 1);

} // namespace mesogran::dem
