// Constitutive interface of the continuum model (issue 5), in the style of deal.II's step-44:
// a law maps a committed material-point state and a strain increment to the trial state at
// the end of the increment, with the tangent consistent with that update. The FE solver keeps
// a committed and a trial state per quadrature point (point_history.hpp) and commits after a
// converged load step. A DEM sample (coupling/) is one more law behind the same call.
//
// Conventions: small strain; tension positive (the continuum convention; the DEM side counts
// compression positive); stresses in Pa; 3D tensors, so that plane strain keeps its
// out-of-plane stress. A plane-strain increment has zero zz, xz and yz components.
#pragma once

#include <deal.II/base/symmetric_tensor.h>

#include <memory>
#include <string>

namespace mesogran::fem {

using Tensor2 = dealii::SymmetricTensor<2, 3>;
using Tensor4 = dealii::SymmetricTensor<4, 3>;

// What a material point carries from one load step to the next.
struct MaterialState {
  Tensor2 stress;                // Pa, tension positive
  Tensor2 plastic_strain;        // accumulated plastic strain
  double plastic_multiplier = 0; // accumulated plastic multiplier (sum of the increments)
  template <class Archive> void serialize(Archive& ar, const unsigned int /*version*/) {
    ar& stress& plastic_strain& plastic_multiplier;
  }
};

// What a law returns for one strain increment.
struct MaterialResponse {
  MaterialState state; // at the end of the increment (the trial state)
  Tensor4 tangent;     // d stress / d strain, consistent with the update, Pa
  bool plastic = false;
  bool apex = false;   // returned to the apex (of the cone or the pyramid)
  unsigned planes = 0; // yield planes active at the return (Mohr-Coulomb: 1 face, 2 an edge)
};

// A material law. Virtual: one call per quadrature point and Newton iteration, where the
// call costs nothing next to the law; a DEM sample is a law too.
class ConstitutiveLaw {
public:
  virtual ~ConstitutiveLaw() = default;
  // State, stress and consistent tangent after strain_increment from the committed state.
  virtual MaterialResponse update(const MaterialState& committed,
                                  const Tensor2& strain_increment) const = 0;
  // Elastic stiffness, for the first iteration of a step and for error estimates, Pa.
  virtual Tensor4 elastic_tangent() const = 0;
  virtual std::string name() const = 0;
};

// Isotropic elastic stiffness lambda I (x) I + 2 mu I^s; young in Pa.
Tensor4 elastic_stiffness(double young, double poisson);

// Linear isotropic elasticity.
class LinearElastic final : public ConstitutiveLaw {
public:
  // Throws InputError unless young > 0 and -1 < poisson < 0.5.
  LinearElastic(double young, double poisson);
  MaterialResponse update(const MaterialState& committed,
                          const Tensor2& strain_increment) const override;
  Tensor4 elastic_tangent() const override { return stiffness_; }
  std::string name() const override { return "linear elastic"; }

private:
  Tensor4 stiffness_;
};

struct DruckerPragerParameters {
  double young = 0;         // Pa
  double poisson = 0;       // -
  double cohesion = 0;      // c of Mohr-Coulomb, Pa
  double friction_deg = 0;  // phi of Mohr-Coulomb, degrees
  double dilatancy_deg = 0; // psi, degrees (psi = phi: associated flow)
  // Linear cohesion softening (Drucker-Prager only): c(kappa) = max(c_r, c - H kappa), kappa
  // the accumulated plastic multiplier (the equivalent plastic shear strain sqrt(2 e^p:e^p)).
  double softening = 0;         // H, Pa per unit plastic shear strain; 0: perfectly plastic
  double residual_cohesion = 0; // c_r, Pa, in [0, c]
};

// Throws InputError, naming the parameter, unless E > 0, -1 < nu < 0.5, c >= 0,
// 0 <= phi < 90, 0 <= psi <= phi, not c = phi = 0, H >= 0 and 0 <= c_r <= c.
void check_frictional_parameters(const DruckerPragerParameters& p);

// Perfectly plastic Drucker-Prager, f = sqrt(J2) + alpha I1 - k, plastic potential
// g = sqrt(J2) + beta I1, matched to Mohr-Coulomb in plane strain:
//   alpha = tan(phi) / sqrt(9 + 12 tan^2 phi), k = 3 c / sqrt(9 + 12 tan^2 phi),
//   beta  = tan(psi) / sqrt(9 + 12 tan^2 psi).
// With associated flow the plane-strain collapse stress is Mohr-Coulomb's exactly (the
// plastic strain rate out of plane vanishes at collapse); with psi < phi it is close.
// Return mapping in closed form (linear in the multiplier), to the cone or to its apex. With
// softening the cone shrinks, k(kappa) = m c(kappa) with m = 3 / sqrt(9 + 12 tan^2 phi); the
// return stays linear on each branch of c (softening, then the residual plateau).
class DruckerPrager final : public ConstitutiveLaw {
public:
  // Throws InputError for unstable or inconsistent parameters (naming the one), and for a
  // softening so steep that the return has no solution (H m >= G + 9 K alpha beta).
  explicit DruckerPrager(const DruckerPragerParameters& p);
  MaterialResponse update(const MaterialState& committed,
                          const Tensor2& strain_increment) const override;
  Tensor4 elastic_tangent() const override { return stiffness_; }
  std::string name() const override { return "Drucker-Prager (plane-strain Mohr-Coulomb match)"; }
  // f of a stress at the accumulated plastic multiplier kappa, Pa: <= 0 admissible.
  double yield_function(const Tensor2& stress, double kappa = 0) const;
  double alpha() const { return alpha_; }
  double beta() const { return beta_; }
  // k at kappa, Pa.
  double k(double kappa = 0) const;

private:
  Tensor4 stiffness_;
  double bulk_, shear_, alpha_, beta_, match_, cohesion_, softening_, residual_;
};

} // namespace mesogran::fem
