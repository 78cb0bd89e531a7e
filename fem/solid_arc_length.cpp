// Arc-length-controlled load steps of QuasiStaticSolid (issue 19 item 4): the path following
// of a multiscale biaxial test through the point where a platen-controlled step finds no
// equilibrium. Each Newton iteration solves, with one factorisation, for the correction a at
// a fixed boundary motion and for the response b to a unit motion of the moving boundary; the
// motion's correction then keeps the iterate on the plane t . du = |t| L sqrt(n).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "base/error.hpp"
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
  dealii::PETScWrappers::MPI::Vector unit(owned_, comm_), delta(owned_, comm_),
      along(owned_, comm_), rate(owned_, comm_), trial(owned_, comm_), probes;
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
  Extras x;
  x.motion = &motion_, x.motion_rate = &rate;
  try {
    for (unsigned it = 0; it <= newton_.max_iterations; ++it) {
      const bool probe = newton_.noise_factor > 0 && it == kNoiseProbeIteration;
      if (probe) probes.reinit(owned_, comm_), probe_residuals(gravity, probes);
      const double sc = assemble(true, step_, gravity, homogeneous_, &x);
      const double residual = rhs_.l2_norm() / std::max(sc, 1e-300);
      if (!std::isfinite(residual)) {
        report.failure = "the residual is not finite";
        break;
      }
      if (probe) report.noise = residual_noise(probes, rhs_, sc);
      report.iterations = it;
      report.residual = residual;
      if (it > 0 && accepts(residual, report)) {
        motion += dm;
        return report;
      }
      if (it == newton_.max_iterations) {
        report.failure = "no convergence in " + std::to_string(it) + " iterations";
        break;
      }
      delta = 0, along = 0;
      linear_solve({{&delta, &rhs_}, {&along, &rate}});
      homogeneous_.distribute(delta);
      motion_.distribute(along);
      // The plane: t . (step + delta + dl along) = target.
      const double tb = last_step_ * along;
      if (!(std::fabs(tb) > 0)) {
        report.failure = "the arc length does not respond to the boundary's motion";
        break;
      }
      const double dl = (target - last_step_ * step_ - last_step_ * delta) / tb;
      delta.add(dl, along);
      if (!std::isfinite(delta.l2_norm()) || !std::isfinite(dl)) {
        report.failure = "the Newton correction is not finite";
        break;
      }
      // Backtracking on the residual; a cut step stays on the plane (delta is normal to t
      // once the first correction has put the iterate on it).
      double s = 1;
      if (newton_.line_search && it > 0) {
        s = backtrack(residual, [&](double t) {
          trial = step_;
          trial.add(t, delta);
          const double st = assemble(false, trial, gravity, homogeneous_);
          return rhs_.l2_norm() / std::max(st, 1e-300);
        });
        if (s < 1) ++report.line_searches;
      }
      step_.add(s, delta);
      dm += s * dl;
      if (std::getenv("MESOGRAN_NEWTON_TRACE"))
        std::fprintf(stderr,
                     "  newton %u (arc length): residual %.3e |correction| %.3e motion %.6g m "
                     "noise %.3e\n",
                     it, residual, s * delta.l2_norm(), motion + dm, report.noise);
      if (small_correction(s * delta.l2_norm(), it, gravity, report)) {
        if (report.converged) {
          motion += dm;
          return report;
        }
        break;
      }
    }
  } catch (const std::exception& e) {
    report.failure = e.what();
  }
  revert();
  return report;
}

} // namespace mesogran::fem
