#include "fem/arc_length.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "fem/noise_floor.hpp"

namespace mesogran::fem {

StepReport arc_length_iterations(const ArcLengthSystem& sys, const NewtonSettings& newton,
                                 const dealii::PETScWrappers::MPI::Vector& last_step, double target,
                                 dealii::PETScWrappers::MPI::Vector& step, double& dm,
                                 double motion) {
  using Vector = dealii::PETScWrappers::MPI::Vector;
  StepReport report;
  Vector delta(step), along(step), rate(step), probes(step);
  for (unsigned it = 0; it <= newton.max_iterations; ++it) {
    // The noise floor, probed before the assembly at step, so that the trial states stay its.
    const bool probe = newton.noise_factor > 0 && it == kNoiseProbeIteration;
    if (probe) sys.probe(step, probes);
    const double sc = sys.assemble(step, rate);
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
      report.failure = "the arc length does not respond to the boundary's motion";
      return report;
    }
    const double dl = (target - last_step * step - last_step * delta) / tb;
    delta.add(dl, along);
    if (!std::isfinite(delta.l2_norm()) || !std::isfinite(dl)) {
      report.failure = "the Newton correction is not finite";
      return report;
    }
    // Backtracking on the residual; a cut step stays on the plane (delta is normal to t once
    // the first correction has put the iterate on it).
    double s = 1;
    if (newton.line_search && it > 0) {
      s = backtrack(residual, [&](double t) {
        Vector trial(step);
        trial.add(t, delta);
        return sys.residual_at(trial);
      });
      if (s < 1) ++report.line_searches;
    }
    step.add(s, delta);
    dm += s * dl;
    delta *= s;
    if (std::getenv("MESOGRAN_NEWTON_TRACE"))
      std::fprintf(stderr,
                   "  newton %u (arc length): residual %.3e |correction| %.3e motion %.6g m "
                   "noise %.3e\n",
                   it, residual, delta.l2_norm(), motion + dm, report.noise);
    if (it > 0 && sys.small_correction(delta, it, report)) return report;
  }
  return report;
}

} // namespace mesogran::fem
