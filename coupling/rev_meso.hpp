// Meso-analysis inside one REV over one committed load step (issue 6, item 3): the grain
// loops of its end state, the second-order meso-work of the step (3.20) averaged over the
// loops (4.4), its kinetic energy and bursts, and the REV's own W2 from its cell, to set
// beside the macro W2 = dsigma : deps of the Gauss point that carries it.
#pragma once

#include <array>

#include "analysis/meso.hpp"
#include "coupling/rev.hpp"

namespace mesogran::coupling {

struct MesoSettings {
  double burst_threshold = 5; // a grain bursts above k x the mean grain kinetic energy
  double burst_gap = 0.1;     // neighbours in a burst: gap below this fraction of r_i + r_j
  int burst_min_grains = 5;
};

struct RevMeso {
  long loops = 0, rattlers = 0;
  std::array<double, 4> loop_fraction{}; // L3, L4, L5, L6+ share of the loops
  double w2_grain = 0; // (3.20) with the grain-averaged meso-stress, |Omega_l|-weighted (4.4), Pa
  double w2_weber = 0; // (3.20) with the partition Weber meso-stress, |Omega_l|-weighted, Pa
  // (3.20) with the thesis's structural Weber meso-stress (3.42), |V^struct|-weighted (4.4):
  // each contact is a side of two loops, so it is about half the macro W2 (docs/meso.md).
  double w2_weber_struct = 0;
  double negative_grain = 0; // share of the loop area where the grain-averaged W2 <= 0
  double w2_cell = 0;        // dsigma : deps of the REV from its cell (3.38), Pa
  double kinetic = 0;        // J at the end of the step
  double kinetic_start = 0;  // J at the start
  long bursts = 0;           // burst clusters at the end of the step
  long burst_grains = 0;
};

// Loops and per-loop measures of the committed REV (the start of the next step).
analysis::MesoState rev_meso_state(const Rev& rev);
// Meso report of the step from start (the committed state's MesoState) to the REV now.
// Signs: compression positive inside analysis; W2 is the same in either convention.
RevMeso rev_meso(const analysis::MesoState& start, double kinetic_start, const Rev& now,
                 const MesoSettings& settings);

} // namespace mesogran::coupling
