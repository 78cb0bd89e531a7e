// Linear elastic-frictional contact law (Cundall & Strack; thesis §2.2.1), split into
// normal, tangential and damping parts as in LAMMPS's GRANULAR sub-models. The force
// kernel (forces.hpp) is a template on the law type, so a second law is a new struct
// with the same three members and inline functions: no virtual call in the inner loop.
#pragma once

#include <cmath>

namespace mesogran::dem {

// Normal part: F_n = k_n delta (2.6), k_n = E 2 r1 r2 / (r1 + r2) (2.7).
struct LinearNormal {
  double young = 356e6; // E, Pa

  // k_n of two grains (2.7); a wall is the limit r2 -> infinity, k_n = 2 E r1.
  double stiffness(double r1, double r2) const { return young * 2.0 * r1 * r2 / (r1 + r2); }
  double wall_stiffness(double r1) const { return 2.0 * young * r1; }
  // Repulsive normal force magnitude for overlap delta > 0 (2.6, 2.8).
  static double force(double kn, double delta) { return kn * delta; }
};

// Tangential part: incremental spring k_t = alpha k_n (2.9, 2.10) with a Coulomb slider (2.16).
// In 2D the tangential displacement is stored as its component along t = ez x n, so the
// rotation correction Delta u_R (2.15) is exact: u rotates with the contact normal.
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
};

// Damping part: optional viscous normal dashpot, c = 2 beta sqrt(m* kn). The thesis uses
// none (beta = 0, damping is Cundall's local one in the integrator); kept for restitution studies.
struct NormalViscousDamping {
  double ratio = 0.0; // beta, fraction of critical damping

  bool active() const { return ratio > 0.0; }
  // Dashpot force on grain 2 along n for normal approach speed vn (positive when closing).
  double force(double kn, double reduced_mass, double vn) const {
    return 2.0 * ratio * std::sqrt(reduced_mass * kn) * vn;
  }
};

// The thesis law: linear normal + incremental Coulomb tangential + optional dashpot.
struct LinearCoulombLaw {
  LinearNormal normal;
  CoulombTangential tangential;
  NormalViscousDamping damping;
  double friction = 0.7002075382097097; // mu = tan(phi) between grains (35 deg)
  double wall_friction = 0.0;           // mu between grains and walls
};

} // namespace mesogran::dem
