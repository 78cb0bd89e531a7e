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
  // depth: differences kept (0: every correction stays plain).
  explicit AndersonMixer(unsigned depth) : depth_(depth) {}
  // x: the current iterate; correction: the plain correction at x, replaced by the
  // accelerated one. It stays plain while no history exists, and when the combination is not
  // finite or over `growth` times the plain one long, which also restarts the history.
  // Collective.
  void accelerate(const Vector& x, Vector& correction, double growth = 10);
  // The same for an iterate with one more unknown (an arc-length step's load parameter):
  // (x, xs) and its correction (correction, fs), the scalar weighted by `weight` in the least
  // squares (its units against the vector's). Use one form per mixer.
  void accelerate(const Vector& x, double xs, Vector& correction, double& fs, double weight,
                  double growth = 10);
  // Differences combined by the last accelerate() (0: the correction stayed plain).
  unsigned used() const { return used_; }

private:
  void restart(); // drops the differences, keeps the last iterate to difference against

  unsigned depth_;
  unsigned used_ = 0;
  std::vector<Vector> dx_, df_;   // oldest first
  std::vector<double> dxs_, dfs_; // their scalar parts (zero without one)
  Vector x_prev_, f_prev_;
  double xs_prev_ = 0, fs_prev_ = 0;
  bool has_prev_ = false;
};

} // namespace mesogran::fem
