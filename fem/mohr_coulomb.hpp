// Perfectly plastic Mohr-Coulomb with non-associated flow (issue 5): yield function
// f = (s1 - s3) + (s1 + s3) sin(phi) - 2 c cos(phi) on the principal stresses s1 >= s2 >= s3
// (tension positive), plastic potential with the dilatancy angle psi in place of phi. The
// return mapping works in the principal frame of the trial stress (de Souza Neto, Peric &
// Owen, Computational Methods for Plasticity, 2008, Box 8.4): to the main plane, to one of
// its two edges, or to the apex, each in closed form (the plasticity is perfect). The
// consistent tangent adds the principal-frame Jacobian to the spin of the frame.
// Unlike the matched Drucker-Prager law, plane-strain collapse is Mohr-Coulomb's for every psi.
#pragma once

#include "fem/constitutive.hpp"

namespace mesogran::fem {

class MohrCoulomb final : public ConstitutiveLaw {
public:
  // The same parameters as DruckerPrager (c, phi, psi of Mohr-Coulomb; no softening); throws
  // InputError for unstable or inconsistent ones.
  explicit MohrCoulomb(const DruckerPragerParameters& p);
  MaterialResponse update(const MaterialState& committed,
                          const Tensor2& strain_increment) const override;
  Tensor4 elastic_tangent() const override { return stiffness_; }
  std::string name() const override { return "Mohr-Coulomb"; }
  // max over the principal-stress planes of f, Pa: <= 0 admissible.
  double yield_function(const Tensor2& stress) const;

private:
  Tensor4 stiffness_;
  double bulk_, shear_, sin_phi_, cos_phi_, sin_psi_, cohesion_;
};

} // namespace mesogran::fem
