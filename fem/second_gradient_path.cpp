// Arc-length-controlled load steps of SecondGradientSolid (issue 19 items 3 and 4): the
// regularised solid past its peak, as QuasiStaticSolid's (fem/solid_arc_length.cpp). Each
// Newton iteration solves for the correction a at a fixed boundary motion and for the
// response b to a unit motion of the moving boundary; the motion's correction keeps the
// iterate on the plane t . du = |t| L sqrt(n), t the last committed step (u, v and lambda).
#include <deal.II/base/mpi.h>
#include <deal.II/dofs/dof_tools.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "base/error.hpp"
#include "fem/boundary.hpp"
#include "fem/noise_floor.hpp"
#include "fem/second_gradient.hpp"

namespace mesogran::fem {

void SecondGradientSolid::make_motion_constraints(unsigned bc, const Vec2& direction) {
  // The lines of homogeneous_, with the moving boundary's inhomogeneity the unit motion and
  // every other boundary value held.
  std::vector<DisplacementBC> unit = bcs_;
  for (DisplacementBC& b : unit)
    b.value = nullptr;
  unit[bc].value = [direction](const dealii::Point<2>&) { return direction; };
  const dealii::PETScWrappers::MPI::Vector zero(owned_, relevant_, comm_);
  motion_.clear();
  motion_.reinit(relevant_);
  dealii::DoFTools::make_hanging_node_constraints(dof_, motion_);
  add_displacement_constraints(dof_, unit, relevant_, zero, true, motion_);
  motion_.close();
}

StepReport SecondGradientSolid::solve(double& motion, const ArcLengthControl& control,
                                      const Vec2& gravity) {
  StepReport report;
  if (control.boundary >= bcs_.size())
    throw InputError("the moving boundary " + std::to_string(control.boundary) +
                     " is not one of the " + std::to_string(bcs_.size()) + " displacement BCs");
  if (!(control.length > 0)) throw InputError("the arc length must be > 0");
  const double tt = last_step_ * last_step_;
  if (!(tt > 0)) {
    report.failure = "arc-length control needs a committed step to follow";
    return report;
  }
  make_constraints(false);
  make_motion_constraints(control.boundary, control.direction);
  dealii::PETScWrappers::MPI::Vector unit(owned_, comm_), delta(owned_, comm_),
      along(owned_, comm_), rate(owned_, comm_), trial(owned_, comm_), probes;
  motion_.distribute(unit);
  const double uu = unit * unit;
  if (!(uu > 0))
    throw InputError("the moving boundary has no constrained displacement along the direction");
  // Predictor: the last step rescaled to the length asked for, its direction kept (a step
  // that moved the platen back predicts the next one moving back too).
  const double target = std::sqrt(tt) * control.length * std::sqrt(double(dof_.n_dofs()));
  const double scale = target / tt;
  step_ = last_step_;
  step_ *= scale;
  homogeneous_.set_zero(step_);
  homogeneous_.distribute(step_);
  double dm = scale * (unit * last_step_) / uu; // motion over the step
  step_.add(dm, unit);
  const auto residual_at = [&](const dealii::PETScWrappers::MPI::Vector& t)
      -> const dealii::PETScWrappers::MPI::Vector& {
    assemble(false, t, gravity, homogeneous_);
    return rhs_;
  };
  try {
    for (unsigned it = 0; it <= newton_.max_iterations; ++it) {
      const bool probe = newton_.noise_factor > 0 && it == kNoiseProbeIteration;
      if (probe)
        probes.reinit(owned_, comm_), probe_sum(step_, newton_.noise_probe, residual_at, probes);
      const double sc = assemble(true, step_, gravity, homogeneous_, &rate);
      const double residual = rhs_.l2_norm() / std::max(sc, 1e-300);
      if (!std::isfinite(residual)) {
        report.failure = "the residual is not finite";
        break;
      }
      if (probe) report.noise = residual_noise(probes, rhs_, sc);
      report.iterations = it;
      report.residual = residual;
      if (it > 0 && accept_residual(residual, newton_.tolerance, newton_.noise_factor, report)) {
        motion += dm;
        return report;
      }
      if (it == newton_.max_iterations) {
        report.failure = "no convergence in " + std::to_string(it) + " iterations";
        break;
      }
      delta = 0, along = 0;
      linear_solve(delta, rhs_);
      linear_solve(along, rate);
      homogeneous_.distribute(delta);
      motion_.distribute(along);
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
      // Backtracking on the residual; a cut step stays on the plane once the first
      // correction has put the iterate on it.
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
      if (it > 0 && small_correction(s * u_norm(delta), it, gravity, report)) {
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
