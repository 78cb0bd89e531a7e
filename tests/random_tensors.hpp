// Random strain and stress tensors for the constitutive tests (finite-difference checks).
#pragma once

#include <random>

#include "fem/constitutive.hpp"

namespace mesogran::fem::test_support {

// Components uniform in [-scale, scale]; plane: zz, xz and yz zero (a plane-strain increment).
inline Tensor2 random_symmetric(std::mt19937& rng, double scale, bool plane) {
  std::uniform_real_distribution<double> u(-1, 1);
  Tensor2 e;
  for (unsigned i = 0; i < 3; ++i)
    for (unsigned j = i; j < 3; ++j)
      e[i][j] = (plane && (i == 2 || j == 2)) ? 0.0 : scale * u(rng);
  return e;
}

} // namespace mesogran::fem::test_support
