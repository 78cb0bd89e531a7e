// The load-step controller of the continuum scenes: which load level (or control displacement)
// the next Newton solve aims at, how a failed solve is cut, how easy steps grow, where the peak
// of a displacement-controlled run is and when the loading ends. Pure bookkeeping: it knows
// neither the mesh nor the law, so `mesogran slope` and `mesogran multiscale` share it, and its
// state is a value that a checkpoint stores field by field.
#pragma once

#include <array>
#include <string>

namespace mesogran::fem {

struct LoadStepSettings {
  double start = 0;             // first load level, reached in one step from the unloaded state
  double end = 1;               // last load level
  double step = 0.1;            // first increment after start
  double min_step = 1e-3;       // a failed step cut below this ends the run (limit reached)
  double max_step = 0.5;        // largest increment
  double growth = 1.5;          // factor on the increment after an easy step
  unsigned easy_iterations = 4; // an easy step: at most this many Newton iterations, no line search
  long ramp_steps = 0; // > 0: the body load is brought on in this many steps at start first
  // Displacement control: after the ramp and the first converged step, each step prescribes
  // a control displacement and the load level is an unknown of the solve.
  bool displacement_control = false;
  double displacement_step = 1e-3;     // [m]
  double min_displacement_step = 1e-4; // a cut below this ends the run [m]
  double max_displacement = 0.1;       // the run ends once the control point moved this far [m]
  double peak_drop = 0.1;              // ... or once the load fell this fraction below its peak
  // > 0: ... or once, past the peak (the load below it), the control point moved this many
  // times its displacement at the peak (issue 19 item 4: "to twice the peak displacement").
  double past_peak = 0;
  // Arc-length runs: past the limit point (below) each step prescribes the control point's
  // displacement by displacement_step instead, the load the unknown (indirect displacement
  // control). At a bifurcation from the peak the normal-plane predictor may follow elastic
  // unloading, where the control point moves back; a prescribed advance keeps the band
  // sliding.
  bool control_point_past_limit = false;
};

// The load has passed a limit point once it fell this fraction below its peak along a followed
// path (a plateau's load wanders by the Newton tolerance, far less; smaller falls are within
// an REV's noise).
constexpr double kLimitPointFall = 1e-3;

// Everything a continued run needs; a checkpoint stores it by name (apps/scenes/continuum_run).
struct LoadStepState {
  long steps = 0;        // converged steps
  double level = 0;      // the level of the step being solved (load control)
  double converged = -1; // level of the last converged step; meaningful when steps > 0
  double previous = 0;   // level of the converged step before it (0 before the second)
  double step = 0;       // current increment
  double displacement_step = 0;
  double ramp = 1;                        // fraction of the body load of the step being solved
  double committed_ramp = 0;              // ... of the last converged step
  double peak = 0, peak_displacement = 0; // displacement control: the largest level, and where
  double peak_ux = 0, peak_uy = 0;        // ... the control point's displacement there (m)
  bool has_peak = false;
  double most_moved = 0;       // the control point's largest displacement so far
  bool moved_back = false;     // ... and whether the last converged step moved it back from there
  long cuts = 0;               // failed solves over the run
  long cuts_here = 0;          // failed solves since the last converged step
  long control_point_from = 0; // first step that control_point_past_limit prescribed (0: none)
  // Every field with its name, one list for saving and loading (a checkpoint reads them back
  // by name).
  template <class S, class F> static void each(S& s, F&& f) {
    f("steps", s.steps);
    f("level", s.level);
    f("converged", s.converged);
    f("previous", s.previous);
    f("step", s.step);
    f("displacement_step", s.displacement_step);
    f("ramp", s.ramp);
    f("committed_ramp", s.committed_ramp);
    f("peak", s.peak);
    f("peak_displacement", s.peak_displacement);
    f("peak_ux", s.peak_ux);
    f("peak_uy", s.peak_uy);
    f("has_peak", s.has_peak);
    f("most_moved", s.most_moved);
    f("moved_back", s.moved_back);
    f("cuts", s.cuts);
    f("cuts_here", s.cuts_here);
    f("control_point_from", s.control_point_from);
  }
};

class LoadStepper {
public:
  // Throws InputError for inconsistent settings (end <= start, min_step > step, ...).
  explicit LoadStepper(const LoadStepSettings& s);
  // A continued run: the state of its checkpoint, with the next step set up from it.
  void resume(const LoadStepState& saved);

  const LoadStepSettings& settings() const { return s_; }
  const LoadStepState& state() const { return st_; }
  // Level of the next solve under load control.
  double level() const { return st_.level; }
  // Fraction of the body load of the next solve (1 once the ramp is over).
  double ramp() const { return st_.ramp; }
  bool ramping() const { return st_.ramp < 1; }
  // True when the next solve prescribes displacement_step() and finds the level.
  bool by_displacement() const;
  double displacement_step() const { return st_.displacement_step; }
  bool any_converged() const { return st_.steps > 0; }
  double converged_level() const { return st_.converged; }
  // The level's change over the last converged step (an arc-length step's predictor).
  double last_increment() const { return st_.converged - st_.previous; }

  // The solve failed: the step is cut. Returns false when it cannot be cut any further (the
  // limit is reached; why() says so). A failure during the ramp is always the limit.
  bool failed(const std::string& why);
  // The solve converged at level reached (the prescribed level under load control) in
  // iterations with line_searches backtracks; moved is the control point's displacement along
  // the controlled direction, u its displacement vector (kept at the peak). Returns false when
  // the loading is over.
  bool converged(double reached, unsigned iterations, unsigned line_searches, double moved,
                 const std::array<double, 2>& u = {{0, 0}});

  // Past the peak (the load below it), the last converged step moved the control point back
  // from its largest displacement: elastic unloading, or a snap-back (the caller tells them
  // apart by whether the band still strains).
  bool moving_back_past_peak() const {
    return st_.has_peak && st_.converged < st_.peak && st_.moved_back;
  }
  // The load fell kLimitPointFall below its peak after it (path following).
  bool past_limit_point() const {
    return st_.has_peak && st_.converged < (1 - kLimitPointFall) * st_.peak;
  }
  // True when the next solve prescribes the control point's displacement (by
  // displacement_step()) although the run is arc-length controlled (control_point_past_limit).
  bool by_control_point() const {
    return s_.control_point_past_limit && by_displacement() && past_limit_point();
  }
  // Failed solves before the step that converged last.
  long last_cuts() const { return last_cuts_; }
  bool limit_reached() const { return limit_; }
  // Why the loading ended: "end of the loading", a limit or a displacement-control stop.
  const std::string& why() const { return why_; }

private:
  bool at_end(double level) const;

  LoadStepSettings s_;
  LoadStepState st_;
  long last_cuts_ = 0;
  bool limit_ = false;
  std::string why_ = "end of the loading";
};

} // namespace mesogran::fem
