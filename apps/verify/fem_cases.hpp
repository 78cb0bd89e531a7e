// Verification cases of the continuum model (`mesogran verify --case i`); MPI must be running.
#pragma once

#include "apps/verify/verification.hpp"

namespace mesogran::app {

// Manufactured solution on the unit square: error in L2 and energy norms, rates, run seconds.
VerifyResult case_manufactured_solution();

} // namespace mesogran::app
