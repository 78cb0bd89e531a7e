// The plastic work of a load step at a material point, and its derivative in the step's strain
// increment: the constraint of dissipation-controlled path following (Gutierrez 2004;
// Verhoosel, Remmers & Gutierrez 2009), which prescribes how much energy a step dissipates
// rather than how far a platen moves, and so follows a softening branch through a snap-back
// (the platen moving back while the band slides on). Independent of the mesh and of the law:
// the plastic strain increment is what the elastic law does not explain,
// de_p = de - C^-1 : (s1 - s0), exact for any law with a constant elastic stiffness C.
#pragma once

#include "fem/constitutive.hpp"

namespace mesogran::fem {

// Plastic work of the step, J/m^3: s1 : (de - compliance : (s1 - s0)), the backward-Euler rule
// of the return mapping (zero for an elastic step; > 0 for a plastic one of Drucker-Prager,
// where s1 : n = k + (alpha - beta) |I1| on the cone. The trapezoidal rule is not: s0 may lie
// deep inside the cone).
double step_dissipation(const Tensor2& s0, const Tensor2& s1, const Tensor2& de,
                        const Tensor4& compliance);

// Its derivative in de at the trial state s1 = s1(de) whose consistent tangent is D = ds1/dde:
// s1 + (de_p - C^-1 : s1) : D; J/m^3 per unit strain.
Tensor2 step_dissipation_gradient(const Tensor2& s0, const Tensor2& s1, const Tensor2& de,
                                  const Tensor4& tangent, const Tensor4& compliance);

} // namespace mesogran::fem
