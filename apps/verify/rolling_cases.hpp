// Verification of the rolling resistance (dem/contact/rolling.hpp): `mesogran verify --case j`.
#pragma once

#include "apps/verify/verification.hpp"

namespace mesogran::app {

// A sphere on a frictional floor with rolling resistance mu_r: at rest below tan th = mu_r,
// rolling at a = 5/7 g (sin th - mu_r cos th) above; the period of a small rolling oscillation
// against the exact two-degree-of-freedom (tangential spring, rolling spring) frequency.
VerifyResult case_rolling();

} // namespace mesogran::app
