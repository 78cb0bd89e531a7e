#include "fem/arc_length.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "base/error.hpp"
#include "fem/anderson.hpp"
#include "fem/noise_floor.hpp"

namespace mesogran::fem {

namespace {

// Iterates from the predictor step (updated in place) with the motion dm over it (the
// predictor's on entry, the converged one on success); last_step is t.
StepReport iterate(const ArcLengthSystem& sys, const NewtonSettings& newton,
                   const dealii::PETScWrappers::MPI::Vector& last_step, double target,
                   dealii::PETScWrappers::MPI::Vector& step, double& dm, double motion) {
  using Vector = dealii::PETScWrappers::MPI::Vector;
  StepReport report;
  Vector delta(step), along(step), rate(step), probes(step), trial(step), plain(step);
  // Anderson mixing of the pair (step, parameter) (fem/anderson.hpp): every plain iterate lies
  // on the plane, so their combinations do too. The parameter weighs as the displacement it
  // moved over the last step (a boundary's motion is one already).
  AndersonMixer mixer(newton.anderson_depth);
  const double weight =
      sys.body_load && sys.last_load != 0 ? last_step.l2_norm() / std::fabs(sys.last_load) : 1.0;
  for (unsigned it = 0; it <= newton.max_iterations; ++it) {
    // The noise floor, probed before the assembly at step, so that the trial states stay its.
    const bool probe = newton.noise_factor > 0 && it == kNoiseProbeIteration;
    if (probe) sys.probe(motion + dm, probes);
    const double sc = sys.assemble(step, motion + dm, rate);
    const double residual = sys.rhs->l2_norm() / std::max(sc, 1e-300);
    if (!std::isfinite(residual)) {
      report.failure = "the residual is not finite";
      return report;
    }
    if (probe) report.noise = residual_noise(probes, *sys.rhs, sc);
    report.iterations = it;
    report.residual = residual;
    if (it > 0 && sys.accepts(residual, report)) return report;
    if (it == newton.max_iterations) {
      report.failure = "no convergence in " + std::to_string(it) + " iterations";
      return report;
    }
    delta = 0, along = 0;
    sys.solve(delta, along, rate);
    // The plane: t . (step + delta + dl along) = target.
    const double tb = last_step * along;
    if (!(std::fabs(tb) > 0)) {
      report.failure = sys.body_load ? "the arc length does not respond to the body load"
                                     : "the arc length does not respond to the boundary's motion";
      return report;
    }
    double dl = (target - last_step * step - last_step * delta) / tb;
    delta.add(dl, along);
    if (!std::isfinite(delta.l2_norm()) || !std::isfinite(dl)) {
      report.failure = "the Newton correction is not finite";
      return report;
    }
    // The plain correction also enters the correction criterion, as in QuasiStaticSolid.
    const bool mixing = newton.anderson_depth > 0 && it > 0;
    if (mixing) {
      plain = delta;
      double mixed = dl;
      mixer.accelerate(step, motion + dm, delta, mixed, weight);
      dl = mixed;
      if (mixer.used() > 0) ++report.accelerated;
    }
    // Backtracking on the residual; a cut step stays on the plane (delta is normal to t once
    // the first correction has put the iterate on it).
    double s = 1;
    if (newton.line_search && it > 0) {
      s = backtrack(residual, [&](double t) {
        trial = step;
        trial.add(t, delta);
        return sys.residual_at(trial, motion + dm + t * dl);
      });
      if (s < 1) ++report.line_searches;
    }
    step.add(s, delta);
    dm += s * dl;
    delta *= s;
    if (std::getenv("MESOGRAN_NEWTON_TRACE"))
      std::fprintf(stderr,
                   "  newton %u (arc length): residual %.3e |correction| %.3e parameter %.6g "
                   "noise %.3e\n",
                   it, residual, delta.l2_norm(), motion + dm, report.noise);
    const bool plain_larger = mixing && plain.l2_norm() > delta.l2_norm();
    if (it > 0 && sys.small_correction(plain_larger ? plain : delta, it, motion + dm, report))
      return report;
  }
  return report;
}

} // namespace

StepReport arc_length_step(const ArcLengthSystem& sys, const NewtonSettings& newton,
                           const ArcLengthControl& control,
                           const dealii::PETScWrappers::MPI::Vector& last_step,
                           dealii::PETScWrappers::MPI::Vector& step, double& motion) {
  StepReport report;
  if (!sys.body_load && control.boundary >= sys.n_bcs)
    throw InputError("the moving boundary " + std::to_string(control.boundary) +
                     " is not one of the " + std::to_string(sys.n_bcs) + " displacement BCs");
  if (!(control.length > 0)) throw InputError("the arc length must be > 0");
  const double tt = last_step * last_step;
  if (!(tt > 0)) {
    report.failure = "arc-length control needs a committed step to follow";
    return report;
  }
  dealii::PETScWrappers::MPI::Vector unit(last_step);
  unit = 0;
  if (!sys.body_load) {
    sys.make_motion();
    sys.motion->distribute(unit); // the unit motion alone: the moving dofs at direction
    if (!(unit * unit > 0))
      throw InputError("the moving boundary has no constrained displacement along the direction");
  }
  // Predictor: the last step, rescaled to the length asked for; it keeps its direction, so a
  // step that moved the platen back predicts the next one moving back too.
  const double target = std::sqrt(tt) * control.length * std::sqrt(double(sys.n_dofs));
  const double scale = target / tt;
  step = last_step;
  step *= scale;
  sys.homogeneous->set_zero(step);
  sys.homogeneous->distribute(step); // hanging nodes; every boundary value zero
  // The parameter over the step: a motion is read off the step's moving dofs.
  double dm = scale * (sys.body_load ? sys.last_load : (unit * last_step) / (unit * unit));
  if (!sys.body_load) step.add(dm, unit);
  try {
    report = iterate(sys, newton, last_step, target, step, dm, motion);
    if (report.converged) {
      motion += dm;
      return report;
    }
  } catch (const std::exception& e) {
    report.failure = e.what();
  }
  sys.revert();
  return report;
}

StepReport load_arc_length_step(ArcLengthSystem sys, const NewtonSettings& newton,
                                const LoadArcLengthControl& control,
                                const dealii::PETScWrappers::MPI::Vector& last_step,
                                dealii::PETScWrappers::MPI::Vector& step, double& lambda) {
  sys.body_load = true;
  sys.last_load = control.last_increment;
  ArcLengthControl c;
  c.length = control.length;
  return arc_length_step(sys, newton, c, last_step, step, lambda);
}

} // namespace mesogran::fem
