// Arc-length-controlled load steps of QuasiStaticSolid (issue 19 item 4): the path following
// of a multiscale biaxial test through the point where a platen-controlled step finds no
// equilibrium, and of a slope past its peak with the gravity factor as the unknown; the
// iterations are fem/arc_length.hpp's, one factorisation for both solves.
#include <algorithm>
#include <cmath>

#include "base/error.hpp"
#include "fem/arc_length.hpp"
#include "fem/solid.hpp"

namespace mesogran::fem {

ArcLengthSystem QuasiStaticSolid::arc_length_system(std::function<Vec2(double)> gravity,
                                                    bool body_load) {
  using Vector = dealii::PETScWrappers::MPI::Vector;
  ArcLengthSystem sys;
  sys.assemble = [this, gravity, body_load](const Vector& st, double load, Vector& r) {
    Extras x;
    if (body_load) // d rhs / d factor: the unit body load
      x.load_rate = &r, x.rate = gravity_rate(gravity, load);
    else // d rhs / d motion: -K_fc e_c
      x.motion = &motion_, x.motion_rate = &r;
    return assemble(true, st, gravity(load), homogeneous_, &x);
  };
  sys.rhs = &rhs_;
  sys.solve = [this, body_load](Vector& d, Vector& a, const Vector& r) {
    linear_solve({{&d, &rhs_}, {&a, &r}});
    homogeneous_.distribute(d);
    (body_load ? homogeneous_ : motion_).distribute(a);
  };
  sys.probe = [this, gravity](double load, Vector& p) { probe_residuals(gravity(load), p); };
  sys.residual_at = [this, gravity](const Vector& trial, double load) {
    const double st = assemble(false, trial, gravity(load), homogeneous_);
    return rhs_.l2_norm() / std::max(st, 1e-300);
  };
  sys.accepts = [this](double residual, StepReport& r) { return accepts(residual, r); };
  sys.small_correction = [this, gravity](const Vector& c, unsigned it, double load, StepReport& r) {
    return small_correction(c.l2_norm(), it, gravity(load), r);
  };
  sys.body_load = body_load;
  sys.n_bcs = static_cast<unsigned>(bcs_.size()), sys.n_dofs = dof_.n_dofs();
  sys.homogeneous = &homogeneous_, sys.motion = &motion_;
  sys.revert = [this] { revert(); };
  return sys;
}

StepReport QuasiStaticSolid::solve(double& motion, const ArcLengthControl& control,
                                   const Vec2& gravity) {
  ArcLengthSystem sys = arc_length_system([gravity](double) { return gravity; }, false);
  sys.make_motion = [&] { make_motion_constraints(control.boundary, control.direction); };
  return arc_length_step(sys, newton_, control, last_step_, step_, motion);
}

StepReport QuasiStaticSolid::solve(const std::function<Vec2(double)>& gravity, double& lambda,
                                   const LoadArcLengthControl& control) {
  return load_arc_length_step(arc_length_system(gravity, true), newton_, control, last_step_, step_,
                              lambda);
}

} // namespace mesogran::fem
