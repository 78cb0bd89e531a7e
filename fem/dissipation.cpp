#include "fem/dissipation.hpp"

namespace mesogran::fem {

double step_dissipation(const Tensor2& s0, const Tensor2& s1, const Tensor2& de,
                        const Tensor4& compliance) {
  return s1 * (de - compliance * (s1 - s0));
}

Tensor2 step_dissipation_gradient(const Tensor2& s0, const Tensor2& s1, const Tensor2& de,
                                  const Tensor4& tangent, const Tensor4& compliance) {
  const Tensor2 plastic = de - compliance * (s1 - s0);
  // d/dde of s1 : plastic = plastic : D + s1 - (C^-1 : s1) : D, C^-1 being symmetric.
  return s1 + (plastic - compliance * s1) * tangent;
}

} // namespace mesogran::fem
