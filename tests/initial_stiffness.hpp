// Test laws: Drucker-Prager's response with its elastic stiffness as tangent (the "initial
// stiffness" iteration), a tangent stiffer than the material, as an REV's contact tangent is.
#pragma once

#include <string>

#include "fem/constitutive.hpp"

namespace mesogran::fem {

class InitialStiffness final : public ConstitutiveLaw {
public:
  explicit InitialStiffness(const DruckerPrager& law) : law_(law) {}
  MaterialResponse update(const MaterialState& committed, const Tensor2& de) const override {
    MaterialResponse r = law_.update(committed, de);
    r.tangent = law_.elastic_tangent();
    return r;
  }
  Tensor4 elastic_tangent() const override { return law_.elastic_tangent(); }
  std::string name() const override { return "initial stiffness"; }

private:
  const DruckerPrager& law_;
};

// The softening sample of the acceleration tests: Drucker-Prager, c = 10 kPa falling to 5 kPa
// at H = 1 MPa, phi = 30, psi = 10 degrees.
inline DruckerPragerParameters softening_sample() {
  DruckerPragerParameters p{50e6, 0.3, 10e3, 30.0, 10.0};
  p.softening = 1e6, p.residual_cohesion = 5e3;
  return p;
}

} // namespace mesogran::fem
