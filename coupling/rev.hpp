// A periodic DEM cell used as the material point of the continuum model (the REV, issue 6).
// It receives the displacement-gradient increment of its Gauss point, imposes it through the
// cell's velocity gradient over a number of time steps, holds the cell until the stress is
// steady, and returns the Love-Weber stress and a tangent.
//
// Conventions here are the continuum's, so that the FE side never flips a sign: stresses
// tension positive and strains extension positive. The DEM underneath (dem::Simulation)
// counts compression positive; the conversion happens in this file only.
#pragma once

#include <Eigen/Dense>

#include "dem/simulation.hpp"

namespace mesogran::coupling {

using Matrix2 = Eigen::Matrix2d;
// Tangent in the (xx, yy, xy) basis: column b is d sigma / d epsilon_b for a symmetric
// perturbation of strain component b (epsilon_xy = epsilon_yx), row a the stress component.
using Tangent3 = Eigen::Matrix3d;

// How an REV is driven through one strain increment and relaxed afterwards.
struct RevDriving {
  double steps_per_strain = 1e5; // time steps per unit of the largest |d grad u| component
  long min_steps = 2;            // at least this many straining steps
  long max_steps = 20000;        // refuse increments that would need more
  // Relaxation ("hold") with the cell at rest after straining, checked every check_interval:
  // steady when |sigma - sigma_previous check| <= stress_tolerance |sigma| and the unbalanced
  // force (2.30) <= unbalanced_tolerance. relax_max_steps = 0: no relaxation (Guo & Zhao).
  long relax_max_steps = 0;
  long check_interval = 50;
  double stress_tolerance = 1e-3;
  double unbalanced_tolerance = 1; // 1: the stress criterion alone
  bool kinetic_stress = true;      // Love-Weber stress with the kinetic term sum m v'(x)v'
};

// What one call measured.
struct RevCall {
  long strain_steps = 0, relax_steps = 0;
  bool steady = true; // relaxation met its criterion (true when none was asked)
  double seconds = 0; // wall time of the call
  double kinetic = 0; // kinetic energy at the end, J
};

// Copies are full in-memory states (a trial REV is a copy of the committed one).
class Rev {
public:
  Rev() = default;
  // Wraps a prepared fully periodic system at rest.
  explicit Rev(dem::Simulation sim);

  // Imposes the displacement-gradient increment dgrad (extension positive; not necessarily
  // symmetric: its skew part spins the cell) and relaxes; throws dem::NumericalError on blow-up.
  RevCall deform(const Matrix2& dgrad, const RevDriving& driving);

  // Love-Weber stress (3.38) of the last measured step, symmetrised, tension positive, Pa.
  Matrix2 stress(bool kinetic = true) const;
  // Contact-stiffness tangent sum_c (kn n(x)l(x)n(x)l + kt t(x)l(x)t(x)l) / V of the current
  // contacts (the affine-motion operator of Guo & Zhao's getStressAndTangent), symmetrised on
  // both pairs of indices; with exclude_sliding, sliding contacts carry no kt.
  Tangent3 contact_tangent(bool exclude_sliding = false) const;
  // Kinetic energy of the grains (fluctuating velocities), J.
  double kinetic_energy() const;
  // Volumetric and total strains accumulated through deform(), extension positive.
  const Matrix2& strain() const { return strain_; }

  dem::Simulation sim;

private:
  Matrix2 strain_ = Matrix2::Zero();
};

// Reference tangent by perturbation: three copies of rev, each given dgrad plus a symmetric
// strain of size delta in one component, minus the response to dgrad alone, over delta.
// delta < 0 perturbs in compression (Guo & Zhao use -2e-5).
Tangent3 perturbation_tangent(const Rev& rev, const Matrix2& dgrad, const RevDriving& driving,
                              double delta);

// Deviator q = sigma_1 - sigma_3 and pressure p = -(sigma_xx + sigma_yy) / 2 of a plane
// stress (tension positive), p compression positive (the thesis's 2D invariants).
double deviator_q(const Matrix2& s);
double pressure_p(const Matrix2& s);

// Component a of a symmetric 2x2 tensor in the (xx, yy, xy) basis, and back.
Eigen::Vector3d voigt(const Matrix2& s);
Matrix2 from_voigt(const Eigen::Vector3d& v);

} // namespace mesogran::coupling
