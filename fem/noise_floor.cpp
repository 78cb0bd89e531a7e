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

void probe_sum(const dealii::PETScWrappers::MPI::Vector& step, double p,
               const std::function<const dealii::PETScWrappers::MPI::Vector&(
                   const dealii::PETScWrappers::MPI::Vector&)>& residual_at,
               dealii::PETScWrappers::MPI::Vector& sum) {
  dealii::PETScWrappers::MPI::Vector trial(step);
  sum = 0;
  for (const auto& [scale, weight] : {std::pair{2.0, 1.0}, {1.0, -3.0}, {-1.0, -1.0}}) {
    trial = step;
    trial *= 1 + scale * p;
    sum.add(weight, residual_at(trial));
  }
}

bool accept_residual(double residual, double tolerance, double factor, StepReport& report) {
  const bool at_floor = residual <= factor * report.noise;
  if (!(residual <= tolerance || at_floor)) return false;
  report.converged = true;
  report.at_noise_floor = residual > tolerance;
  return true;
}

void QuasiStaticSolid::probe_residuals(const Vec2& gravity,
                                       dealii::PETScWrappers::MPI::Vector& sum) {
  probe_sum(
      step_, newton_.noise_probe,
      [&](const dealii::PETScWrappers::MPI::Vector& trial)
          -> const dealii::PETScWrappers::MPI::Vector& {
        assemble(false, trial, gravity, homogeneous_);
        return rhs_;
      },
      sum);
}

} // namespace mesogran::fem
