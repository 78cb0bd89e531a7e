// Arc-length-controlled load steps of QuasiStaticSolid (issue 19 item 4): the path following
// of a multiscale biaxial test through the point where a platen-controlled step finds no
// equilibrium; the iterations are fem/arc_length.hpp's, one factorisation for both solves.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "base/error.hpp"
#include "fem/arc_length.hpp"
#include "fem/noise_floor.hpp"
#include "fem/solid.hpp"

namespace mesogran::fem {

StepReport QuasiStaticSolid::solve(double& motion, const ArcLengthControl& control,
                                   const Vec2& gravity) {
  StepReport report;
  if (control.boundary >= bcs_.size())
    throw InputError("the moving boundary " + std::to_string(control.boundary) +
                     " is not one of the " + std::to_string(bcs_.size()) + " displacement BCs");
  if (!(control.length > 0)) throw InputError("the arc length must be > 0");
  if (newton_.anderson_depth > 0)
    throw InputError("Anderson acceleration is for steps without path following");
  const double tt = last_step_ * last_step_;
  if (!(tt > 0)) {
    report.failure = "arc-length control needs a committed step to follow";
    return report;
  }
  make_motion_constraints(control.boundary, control.direction);
  dealii::PETScWrappers::MPI::Vector unit(owned_, comm_);
  motion_.distribute(unit);
  const double uu = unit * unit;
  if (!(uu > 0))
    throw InputError("the moving boundary has no constrained displacement along the direction");
  // Predictor: the last step, rescaled to the length asked for; it keeps its direction, so a
  // step that moved the platen back predicts the next one moving back too.
  const double target = std::sqrt(tt) * control.length * std::sqrt(double(dof_.n_dofs()));
  const double scale = target / tt;
  step_ = last_step_;
  step_ *= scale;
  homogeneous_.set_zero(step_);
  homogeneous_.distribute(step_);               // hanging nodes; every boundary value zero
  double dm = scale * (unit * last_step_) / uu; // motion over the step
  step_.add(dm, unit);
  ArcLengthSystem sys;
  sys.assemble = [&](const dealii::PETScWrappers::MPI::Vector& st,
                     dealii::PETScWrappers::MPI::Vector& r) {
    Extras x;
    x.motion = &motion_, x.motion_rate = &r;
    return assemble(true, st, gravity, homogeneous_, &x);
  };
  sys.rhs = &rhs_;
  sys.solve = [&](dealii::PETScWrappers::MPI::Vector& d, dealii::PETScWrappers::MPI::Vector& a,
                  const dealii::PETScWrappers::MPI::Vector& r) {
    linear_solve({{&d, &rhs_}, {&a, &r}});
    homogeneous_.distribute(d);
    motion_.distribute(a);
  };
  sys.probe = [&](const dealii::PETScWrappers::MPI::Vector&,
                  dealii::PETScWrappers::MPI::Vector& p) { probe_residuals(gravity, p); };
  sys.residual_at = [&](const dealii::PETScWrappers::MPI::Vector& trial) {
    const double st = assemble(false, trial, gravity, homogeneous_);
    return rhs_.l2_norm() / std::max(st, 1e-300);
  };
  sys.accepts = [&](double residual, StepReport& r) { return accepts(residual, r); };
  sys.small_correction = [&](const dealii::PETScWrappers::MPI::Vector& c, unsigned it,
                             StepReport& r) {
    return small_correction(c.l2_norm(), it, gravity, r);
  };
  try {
    report = arc_length_iterations(sys, newton_, last_step_, target, step_, dm, motion);
    if (report.converged) {
      motion += dm;
      return report;
    }
  } catch (const std::exception& e) {
    report.failure = e.what();
  }
  revert();
  return report;
}

} // namespace mesogran::fem
