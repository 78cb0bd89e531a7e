// Dissipation-controlled load steps of QuasiStaticSolid (issue 19 item 4): the path following
// that takes a softening test through its snap-back. Each Newton iteration solves for the
// correction of the displacement at a fixed boundary motion, a, and for the response to a unit
// motion of the moving boundary, b, with one factorisation; the motion's correction then
// satisfies the linearised constraint dissipation(du + a + dm b) = prescribed.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "base/error.hpp"
#include "fem/boundary.hpp"
#include "fem/solid.hpp"

namespace mesogran::fem {

namespace {
// Relative residual below which the Newton iteration imposes the dissipation constraint.
constexpr double kConstrainBelow = 1e-2;
// A residual this many times the predictor's, or a dissipation this many times the one asked
// for, ends the step as diverged (the caller cuts it) rather than after every iteration.
constexpr double kDiverged = 1e3;
} // namespace

void QuasiStaticSolid::make_motion_constraints(unsigned bc, const Vec2& direction) {
  // The same lines as homogeneous_ (the global tangent's constrained rows), with the moving
  // boundary's inhomogeneity the unit motion: each other BC's value is dropped (held).
  const dealii::PETScWrappers::MPI::Vector zero(owned_, relevant_, comm_);
  fill_constraints(unit_motion_bcs(bcs_, bc, direction), zero, true, motion_);
}

StepReport QuasiStaticSolid::solve(double& motion, const DissipationControl& control,
                                   const Vec2& gravity) {
  StepReport report;
  if (control.boundary >= bcs_.size())
    throw InputError("the moving boundary " + std::to_string(control.boundary) +
                     " is not one of the " + std::to_string(bcs_.size()) + " displacement BCs");
  if (!(control.dissipation > 0) || !(control.tolerance > 0))
    throw InputError("the dissipation to prescribe and its tolerance must be > 0");
  if (!(last_dissipation_ > 0)) {
    report.failure = "dissipation control needs a committed step that dissipated";
    return report;
  }
  make_motion_constraints(control.boundary, control.direction);
  dealii::PETScWrappers::MPI::Vector unit(owned_, comm_), delta(owned_, comm_),
      along(owned_, comm_), rate(owned_, comm_), gradient(owned_, comm_), trial(owned_, comm_);
  motion_.distribute(unit); // the unit motion alone: the moving dofs at direction, all else 0
  const double uu = unit * unit;
  if (!(uu > 0))
    throw InputError("the moving boundary has no constrained displacement along the direction");
  // Predictor: the last committed step, scaled to the dissipation asked for (at most 1x) and
  // with every other boundary value held. Scaling keeps its direction, so a step that moved
  // the platen back (a snap-back) predicts the next one moving back too.
  const double previous = (unit * last_step_) / uu;
  const double scale = std::min(1.0, control.dissipation / last_dissipation_);
  step_ = last_step_;
  step_ *= scale;
  homogeneous_.set_zero(step_);
  homogeneous_.distribute(step_); // hanging nodes; every boundary value zero
  double dm = scale * previous;   // motion over the step
  step_.add(dm, unit);
  Extras x;
  x.want_dissipation = true;
  x.compliance = dealii::invert(law_->elastic_tangent());
  x.motion = &motion_, x.motion_rate = &rate, x.dissipation_gradient = &gradient;
  double first_residual = 0;
  try {
    for (unsigned it = 0; it <= newton_.max_iterations; ++it) {
      const double sc = assemble(true, step_, gravity, homogeneous_, &x);
      const double residual = rhs_.l2_norm() / std::max(sc, 1e-300);
      const double mismatch = x.dissipation / control.dissipation - 1;
      if (!std::isfinite(residual) || !std::isfinite(mismatch)) {
        report.failure = "the residual is not finite";
        break;
      }
      report.iterations = it;
      report.residual = residual;
      if (it == 0) first_residual = residual;
      if (residual > kDiverged * std::max(first_residual, 1e-3) ||
          std::fabs(mismatch) > kDiverged) {
        report.failure = "diverged (residual " + std::to_string(residual) + ", dissipation " +
                         std::to_string(x.dissipation) + " J/m)";
        break;
      }
      if (residual <= newton_.tolerance && std::fabs(mismatch) <= control.tolerance) {
        report.converged = true;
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
      // Far from equilibrium the linearised constraint is a poor guide (the predictor's
      // residual is of order 1, and one correction could move the platen by metres): first
      // equilibrium at the predicted motion, then the constraint.
      double dl = 0;
      if (residual < kConstrainBelow) {
        const double gb = gradient * along;
        if (!(std::fabs(gb) > 0)) {
          report.failure = "the dissipation does not respond to the boundary's motion";
          break;
        }
        dl = (control.dissipation - x.dissipation - gradient * delta) / gb;
        delta.add(dl, along);
      }
      if (!std::isfinite(delta.l2_norm()) || !std::isfinite(dl)) {
        report.failure = "the Newton correction is not finite";
        break;
      }
      // Backtracking on both parts of the system: the force residual and the constraint's.
      const double weight = dl != 0 ? 1.0 : 0.0;
      const double merit = std::hypot(residual, weight * mismatch);
      double s = 1;
      if (newton_.line_search) {
        s = backtrack(merit, [&](double t) {
          trial = step_;
          trial.add(t, delta);
          Extras y;
          y.want_dissipation = true, y.compliance = x.compliance;
          const double st = assemble(false, trial, gravity, homogeneous_, &y);
          return std::hypot(rhs_.l2_norm() / std::max(st, 1e-300),
                            weight * (y.dissipation / control.dissipation - 1));
        });
        if (s < 1) ++report.line_searches;
      }
      step_.add(s, delta);
      dm += s * dl;
      if (std::getenv("MESOGRAN_NEWTON_TRACE"))
        std::fprintf(stderr,
                     "  newton %u (dissipation): residual %.3e dissipation %.6g / %.6g J/m "
                     "motion %.6g m\n",
                     it, residual, x.dissipation, control.dissipation, motion + dm);
    }
  } catch (const std::exception& e) {
    report.failure = e.what();
  }
  revert();
  return report;
}

} // namespace mesogran::fem
