// Normal sub-model: linear spring on the overlap (thesis §2.2.1).
#pragma once

namespace mesogran::dem {

// F_n = k_n delta (2.6) with k_n = E 2 r1 r2 / (r1 + r2) (2.7).
struct LinearNormal {
  double young = 356e6; // E, Pa

  // 2 r1 r2 / (r1 + r2), m: what E multiplies in (2.7); a wall is r2 -> infinity, 2 r1.
  static double harmonic(double r1, double r2) { return 2.0 * r1 * r2 / (r1 + r2); }
  static double wall_harmonic(double r1) { return 2.0 * r1; }
  // k_n from the harmonic radius the pair list stores (2.7): what the force kernel applies.
  double stiffness(double harmonic_radius) const { return young * harmonic_radius; }
  // k_n of two grains (2.7), as the time-step bound evaluates it (equal up to rounding).
  double stiffness(double r1, double r2) const { return young * 2.0 * r1 * r2 / (r1 + r2); }
  double wall_stiffness(double r1) const { return 2.0 * young * r1; }
  // Repulsive elastic force for overlap delta > 0 (2.6, 2.8).
  static double force(double kn, double delta) { return kn * delta; }
};

} // namespace mesogran::dem
