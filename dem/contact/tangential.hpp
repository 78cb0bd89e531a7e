// Tangential sub-model: incremental spring with a Coulomb slider (thesis §2.2.1).
#pragma once

#include <cmath>

namespace mesogran::dem {

// k_t = alpha k_n (2.9, 2.10), |F_t| <= mu F_n (2.16). In 2D the tangential displacement is
// stored as its component along t = ez x n, so the rotation correction Delta u_R (2.15) is
// exact: u rotates with the contact normal.
struct CoulombTangential {
  double stiffness_ratio = 0.42; // alpha = kt/kn

  double stiffness(double kn) const { return stiffness_ratio * kn; }
  // Adds the increment du (2.14) to ut, clips it to the Coulomb cone mu*fn (2.16); returns the
  // tangential force on grain 2 and adds the slip dissipation Ft . du_slip (3.17) to dissipated.
  static double update(double& ut, double du, double kt, double fn, double mu, double& dissipated) {
    ut += du;
    double ft = -kt * ut;
    const double limit = mu * fn;
    if (std::fabs(ft) > limit) {
      const double clipped = std::copysign(limit, ft);
      dissipated += (ft - clipped) * clipped / kt; // |Ft| |du_slip|, >= 0
      ft = clipped;
      ut = -clipped / kt;
    }
    return ft;
  }
  // Force of the stored displacement, without a new increment.
  static double force(double kt, double ut) { return -kt * ut; }
};

} // namespace mesogran::dem
