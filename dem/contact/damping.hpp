// Damping sub-model: optional viscous normal dashpot.
#pragma once

#include <cmath>

namespace mesogran::dem {

// c = 2 beta sqrt(m* kn). The thesis uses none (beta = 0, its damping is Cundall's local one
// in the integrator, 2.29); kept for restitution studies.
struct NormalViscousDamping {
  double ratio = 0.0; // beta, fraction of critical damping

  bool active() const { return ratio > 0.0; }
  // Dashpot force on grain 2 along n for normal approach speed vn (positive when closing).
  double force(double kn, double reduced_mass, double vn) const {
    return 2.0 * ratio * std::sqrt(reduced_mass * kn) * vn;
  }
};

} // namespace mesogran::dem
