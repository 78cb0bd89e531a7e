// Rolling sub-model: elastic-plastic rolling resistance, Ai et al. (2011) "type C" without its
// viscous part (YADE's CohFrictMat moment law has the same spring and cap).
#pragma once

#include <cmath>

namespace mesogran::dem {

// M_r = -k_r theta_r with k_r = beta_r k_n R_r^2, capped at |M_r| <= mu_r R_r F_n, where
// theta_r accumulates the relative rolling rotation (omega_1 - omega_2) dt and R_r = r1 r2 /
// (r1 + r2) is the rolling radius (r1 at a wall). Off (no history, no cost) when mu_r = 0.
// Not in the thesis (§2.2.1 has round grains without moments): an extension for angular grains.
struct ElasticPlasticRolling {
  double coefficient = 0.0;     // mu_r, dimensionless rolling friction
  double stiffness_ratio = 1.0; // beta_r in k_r = beta_r k_n R_r^2

  bool active() const { return coefficient > 0.0; }
  // R_r from the harmonic radius 2 r1 r2 / (r1 + r2) the pair list stores.
  static double radius(double harmonic_radius) { return 0.5 * harmonic_radius; }
  double stiffness(double kn, double rolling_radius) const {
    return stiffness_ratio * kn * rolling_radius * rolling_radius;
  }
  // Adds dtheta to theta, caps the moment at mu_r R_r fn; returns the moment on body 1 and adds
  // the rolling dissipation |M_r| |dtheta_plastic| to dissipated.
  double update(double& theta, double dtheta, double kr, double rolling_radius, double fn,
                double& dissipated) const {
    theta += dtheta;
    double m = -kr * theta;
    const double limit = coefficient * rolling_radius * fn;
    if (std::fabs(m) > limit) {
      const double capped = std::copysign(limit, m);
      dissipated += (m - capped) * capped / kr;
      m = capped;
      theta = -capped / kr;
    }
    return m;
  }
  // Energy stored by the rolling spring.
  static double energy(double kr, double theta) { return 0.5 * kr * theta * theta; }
};

} // namespace mesogran::dem
