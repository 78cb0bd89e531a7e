// Anderson acceleration of a fixed-point iteration x <- x + f(x) (Anderson 1965; type II in
// Walker & Ni 2011). The solver's Newton step is such an iteration whenever its tangent is not
// the consistent one: an REV's contact tangent is stiffer than the REV, so near a peak the
// plain iteration contracts by only ~0.95 per step (issue 19). The mixer keeps the last
// `depth` differences of iterates and corrections and returns the correction that cancels
// their least-squares combination; on a linear problem this is GMRES on K^-1 r.
#pragma once

#include <deal.II/lac/petsc_vector.h>

#include <vector>

namespace mesogran::fem {

class AndersonMixer {
public:
  using Vector = dealii::PETScWrappers::MPI::Vector;
  // depth: differences kept (0: the plain correction is returned).
  explicit AndersonMixer(unsigned depth) : depth_(depth) {}
  // Forgets the history (a new load step, or after a rejected combination).
  void reset();
  // x: the current iterate, f: the plain correction at x. Returns the accelerated correction
  // in d (same layout); it is f itself while no history exists or when the combination is not
  // finite or over `growth` times |f| long, which also restarts the history. Collective.
  void accelerate(const Vector& x, const Vector& f, Vector& d, double growth = 10);
  // Differences used by the last accelerate() (0: plain).
  unsigned used() const { return used_; }

private:
  void restart(); // drops the differences, keeps the last iterate to difference against

  unsigned depth_;
  unsigned used_ = 0;
  std::vector<Vector> dx_, df_; // oldest first
  Vector x_prev_, f_prev_;
  bool has_prev_ = false;
};

} // namespace mesogran::fem
