// Arc-length-controlled load steps of SecondGradientSolid (issue 19 items 3 and 4): the
// regularised solid past its peak, with QuasiStaticSolid's iterations (fem/arc_length.hpp);
// t, the last committed step, holds u, v and lambda.
#include <deal.II/base/mpi.h>
#include <deal.II/dofs/dof_tools.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "base/error.hpp"
#include "fem/arc_length.hpp"
#include "fem/boundary.hpp"
#include "fem/noise_floor.hpp"
#include "fem/second_gradient.hpp"

namespace mesogran::fem {

void SecondGradientSolid::make_motion_constraints(unsigned bc, const Vec2& direction) {
  // The lines of homogeneous_, with the moving boundary's inhomogeneity the unit motion and
  // every other boundary value held.
  const dealii::PETScWrappers::MPI::Vector zero(owned_, relevant_, comm_);
  fill_constraints(unit_motion_bcs(bcs_, bc, direction), zero, true, motion_);
}

ArcLengthSystem SecondGradientSolid::arc_length_system(std::function<Vec2(double)> gravity,
                                                       bool body_load) {
  using Vector = dealii::PETScWrappers::MPI::Vector;
  make_constraints(false);
  ArcLengthSystem sys;
  sys.assemble = [this, gravity, body_load](const Vector& st, double load, Vector& r) {
    if (body_load) // d rhs / d factor: the unit body load
      return assemble(true, st, gravity(load), homogeneous_, nullptr, &r,
                      gravity_rate(gravity, load));
    return assemble(true, st, gravity(load), homogeneous_, &r); // -K_fc e_c
  };
  sys.rhs = &rhs_;
  sys.solve = [this, body_load](Vector& d, Vector& a, const Vector& r) {
    linear_solve({{&d, &rhs_}, {&a, &r}});
    homogeneous_.distribute(d);
    (body_load ? homogeneous_ : motion_).distribute(a);
  };
  sys.probe = [this, gravity](double load, Vector& p) { probe_residuals(gravity(load), p); };
  sys.residual_at = [this, gravity](const Vector& trial, double load) {
    const double sc = assemble(false, trial, gravity(load), homogeneous_);
    return rhs_.l2_norm() / std::max(sc, 1e-300);
  };
  sys.accepts = [this](double residual, StepReport& r) {
    return accept_residual(residual, newton_.tolerance, newton_.noise_factor, r);
  };
  // The correction criterion on the displacement dofs alone (v and lambda have other units).
  sys.small_correction = [this, gravity](const Vector& c, unsigned it, double load, StepReport& r) {
    return small_correction(u_norm(c), it, gravity(load), r);
  };
  sys.body_load = body_load;
  sys.n_bcs = static_cast<unsigned>(bcs_.size()), sys.n_dofs = dof_.n_dofs();
  sys.homogeneous = &homogeneous_, sys.motion = &motion_;
  sys.revert = [this] { revert(); };
  return sys;
}

StepReport SecondGradientSolid::solve(double& motion, const ArcLengthControl& control,
                                      const Vec2& gravity) {
  ArcLengthSystem sys = arc_length_system([gravity](double) { return gravity; }, false);
  sys.make_motion = [&] { make_motion_constraints(control.boundary, control.direction); };
  return finished(arc_length_step(sys, newton_, control, last_step_, step_, motion), gravity);
}

StepReport SecondGradientSolid::solve(const std::function<Vec2(double)>& gravity, double& lambda,
                                      const LoadArcLengthControl& control) {
  const StepReport r = load_arc_length_step(arc_length_system(gravity, true), newton_, control,
                                            last_step_, step_, lambda);
  return finished(r, gravity(lambda));
}

} // namespace mesogran::fem
