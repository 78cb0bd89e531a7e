#include "fem/noise_floor.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include "fem/solid.hpp"

namespace mesogran::fem {

double residual_noise(const dealii::PETScWrappers::MPI::Vector& probe_sum,
                      const dealii::PETScWrappers::MPI::Vector& residual, double scale) {
  dealii::PETScWrappers::MPI::Vector d(probe_sum);
  d.add(3.0, residual);
  return d.l2_norm() / (std::sqrt(20.0) * std::max(scale, 1e-300));
}

void QuasiStaticSolid::probe_residuals(const Vec2& gravity,
                                       dealii::PETScWrappers::MPI::Vector& sum) {
  dealii::PETScWrappers::MPI::Vector trial(step_);
  sum = 0;
  for (const auto& [scale, weight] : {std::pair{2.0, 1.0}, {1.0, -3.0}, {-1.0, -1.0}}) {
    trial = step_;
    trial *= 1 + scale * newton_.noise_probe;
    assemble(false, trial, gravity, homogeneous_);
    sum.add(weight, rhs_);
  }
}

} // namespace mesogran::fem
