// The noise floor of a rough point law (issue 19, item 4). An REV's stress is a rough function
// of its strain increment: its contacts open, close and slide at thresholds, so its response
// has slope changes everywhere (docs/multiscale.md, "Where it stops"). Newton's residual cannot
// fall below the size of those fluctuations at the scale of its own corrections, and near a
// peak every step failed there. The floor is measured at the iterate u of a step by three probe
// changes of the step, u (1 - p), u (1 + p) and u (1 + 2 p): the third difference
//   r(u (1 + 2 p)) - 3 r(u (1 + p)) + 3 r(u) - r(u (1 - p))
// cancels the response's linear and quadratic parts (a smooth law leaves O(p^3) of the step's
// forces) and keeps, of fluctuations e independent at the four points, sqrt(20) times their
// size. A kink of the response inside the probe interval (a point that starts to yield) reads
// as noise too, so the criterion is for rough laws only.
#pragma once

#include <deal.II/lac/petsc_vector.h>

#include <functional>

namespace mesogran::fem {

struct StepReport;

// |probes + 3 residual| / (sqrt 20 scale): the size of the residual's fluctuation relative to
// the force scale, from probes = r(u (1 + 2 p)) - 3 r(u (1 + p)) - r(u (1 - p)) and r(u).
double residual_noise(const dealii::PETScWrappers::MPI::Vector& probe_sum,
                      const dealii::PETScWrappers::MPI::Vector& residual, double scale);

// sum = r(u (1 + 2 p)) - 3 r(u (1 + p)) - r(u (1 - p)) for the step u, residual_at(trial)
// giving r there (any solver's residual assembly).
void probe_sum(const dealii::PETScWrappers::MPI::Vector& step, double p,
               const std::function<const dealii::PETScWrappers::MPI::Vector&(
                   const dealii::PETScWrappers::MPI::Vector&)>& residual_at,
               dealii::PETScWrappers::MPI::Vector& sum);

// Newton's acceptance with the noise criterion: residual at most tolerance, or at most
// factor x the measured noise (0: not measured); sets converged and at_noise_floor.
bool accept_residual(double residual, double tolerance, double factor, StepReport& report);

} // namespace mesogran::fem
