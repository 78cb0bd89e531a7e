// A test law: Drucker-Prager's response with its elastic stiffness as tangent (the "initial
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

} // namespace mesogran::fem
