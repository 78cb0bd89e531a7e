#include "fem/load_stepping.hpp"

#include <algorithm>
#include <cmath>

#include "base/error.hpp"

namespace mesogran::fem {

LoadStepper::LoadStepper(const LoadStepSettings& s) : s_(s) {
  if (!(s_.end > s_.start)) throw InputError("the last load level must exceed the first");
  if (!(s_.step > 0) || s_.min_step > s_.step)
    throw InputError("the load step must be positive and at least the smallest step");
  if (s_.max_step < s_.step) throw InputError("the largest load step must be at least the step");
  if (s_.growth < 1) throw InputError("the step growth must be at least 1");
  if (s_.displacement_control && s_.min_displacement_step > s_.displacement_step)
    throw InputError("the displacement step must be at least the smallest displacement step");
  if (s_.past_peak < 0) throw InputError("the past-peak multiple must not be negative");
  st_.level = s_.start;
  st_.step = s_.step;
  st_.displacement_step = s_.displacement_step;
  st_.ramp = s_.ramp_steps > 0 ? 1.0 / static_cast<double>(s_.ramp_steps) : 1.0;
}

void LoadStepper::resume(const LoadStepState& saved) {
  st_ = saved;
  // Stopped at the limit (the step cut below its minimum): a resume, with other Solver
  // settings, starts again from the last converged level with the scene's steps.
  if (st_.steps > 0 &&
      (st_.step < s_.min_step ||
       (s_.displacement_control && st_.displacement_step < s_.min_displacement_step))) {
    st_.step = s_.step;
    st_.displacement_step = s_.displacement_step;
    st_.cuts_here = 0;
  }
  // A resume never steps further than the scene asks (its control may have changed).
  st_.displacement_step = std::min(st_.displacement_step, s_.displacement_step);
  // Stopped right after a failed solve: failed() already set the next attempt (the halved
  // step, its level, the first level's approach to rest) and the cuts the next converged step
  // reports; rebuilding them from the last converged level would forget the cuts.
  if (st_.cuts_here > 0) return;
  if (st_.committed_ramp < 1) { // the ramp goes on from its last converged step
    st_.ramp = std::min(1.0, st_.committed_ramp + 1.0 / static_cast<double>(s_.ramp_steps));
    st_.level = st_.converged;
  } else {
    st_.ramp = 1;
    st_.level = std::min(st_.converged + st_.step, s_.end);
  }
}

bool LoadStepper::by_displacement() const {
  return s_.displacement_control && any_converged() && st_.committed_ramp >= 1;
}

bool LoadStepper::at_end(double level) const {
  return level >= s_.end - 1e-12 * std::fabs(s_.end);
}

bool LoadStepper::failed(const std::string& why) {
  if (ramping()) { // the body load alone is too much
    limit_ = true;
    why_ = "the body-load ramp failed at " + std::to_string(st_.ramp) + " of its magnitude: " + why;
    return false;
  }
  ++st_.cuts, ++st_.cuts_here;
  why_ = "Newton failed at the smallest step: " + why;
  if (by_displacement()) {
    st_.displacement_step *= 0.5;
    limit_ = st_.displacement_step < s_.min_displacement_step;
    return !limit_;
  }
  st_.step *= 0.5;
  if (st_.step < s_.min_step) {
    limit_ = true;
    return false;
  }
  // Even the first level failed: come closer to the unloaded state.
  st_.level = any_converged() ? st_.converged + st_.step
                              : s_.start * std::pow(0.5, static_cast<double>(st_.cuts_here));
  return true;
}

bool LoadStepper::converged(double reached, unsigned iterations, unsigned line_searches,
                            double moved, const std::array<double, 2>& u) {
  const bool displaced = by_displacement();
  const bool pointed = by_control_point();
  st_.previous = st_.steps > 0 ? st_.converged : 0.0;
  ++st_.steps;
  if (pointed && st_.control_point_from == 0) st_.control_point_from = st_.steps;
  if (displaced) st_.level = reached;
  st_.converged = st_.level;
  st_.committed_ramp = st_.ramp;
  last_cuts_ = st_.cuts_here;
  st_.cuts_here = 0;
  why_ = "end of the loading";
  const bool easy = iterations <= s_.easy_iterations && line_searches == 0;
  if (ramping()) { // still bringing the body load on at the first level
    st_.ramp = std::min(1.0, st_.ramp + 1.0 / static_cast<double>(s_.ramp_steps));
    return true;
  }
  if (s_.displacement_control) {
    st_.moved_back = moved < st_.most_moved;
    st_.most_moved = std::max(st_.most_moved, moved);
    if (!st_.has_peak || st_.level > st_.peak) {
      st_.peak = st_.level, st_.peak_displacement = moved;
      st_.peak_ux = u[0], st_.peak_uy = u[1];
      st_.has_peak = true;
    }
    if (at_end(st_.level)) return false;
    if (moved >= s_.max_displacement) {
      why_ = "the control point moved Max displacement";
      return false;
    }
    if (st_.level < (1 - s_.peak_drop) * st_.peak) {
      why_ = "the load fell Peak drop below its peak";
      return false;
    }
    if (s_.past_peak > 0 && st_.level < st_.peak && st_.peak_displacement > 0 &&
        moved >= s_.past_peak * st_.peak_displacement) {
      why_ = "past the peak, the control point moved Past peak times its displacement there";
      return false;
    }
    if (easy)
      st_.displacement_step = std::min(s_.growth * st_.displacement_step, s_.displacement_step);
    return true;
  }
  if (at_end(st_.level)) return false;
  if (easy) st_.step = std::min(st_.step * s_.growth, s_.max_step);
  st_.level = std::min(st_.level + st_.step, s_.end);
  return true;
}

} // namespace mesogran::fem
