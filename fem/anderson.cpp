#include "fem/anderson.hpp"

#include <deal.II/lac/lapack_full_matrix.h>
#include <deal.II/lac/vector.h>

#include <cmath>

namespace mesogran::fem {

void AndersonMixer::restart() {
  dx_.clear(), df_.clear();
  used_ = 0;
}

void AndersonMixer::accelerate(const Vector& x, Vector& correction, double growth) {
  used_ = 0;
  if (depth_ == 0) return;
  if (has_prev_) {
    Vector dx(x), df(correction);
    dx -= x_prev_, df -= f_prev_;
    if (dx_.size() == depth_) dx_.erase(dx_.begin()), df_.erase(df_.begin());
    dx_.push_back(std::move(dx)), df_.push_back(std::move(df));
  }
  x_prev_ = x, f_prev_ = correction, has_prev_ = true; // f_prev_ is the plain f from here on
  const Vector& f = f_prev_;
  const unsigned m = static_cast<unsigned>(df_.size());
  if (m == 0) return;
  // gamma = argmin |f - dF gamma|, by the pseudo-inverse of the small Gram matrix (the
  // differences become nearly parallel as the iteration converges).
  dealii::LAPACKFullMatrix<double> gram(m, m);
  dealii::Vector<double> rhs(m), gamma(m);
  for (unsigned i = 0; i < m; ++i) {
    rhs(i) = df_[i] * f;
    for (unsigned j = 0; j <= i; ++j)
      gram(i, j) = gram(j, i) = df_[i] * df_[j];
  }
  if (!(gram(m - 1, m - 1) > 0) || !std::isfinite(gram(m - 1, m - 1))) {
    restart();
    return;
  }
  gram.compute_inverse_svd(1e-12); // singular values below 1e-12 x the largest dropped
  gram.vmult(gamma, rhs);
  for (unsigned i = 0; i < m; ++i) {
    correction.add(-gamma(i), dx_[i]);
    correction.add(-gamma(i), df_[i]);
  }
  const double nd = correction.l2_norm(), nf = f.l2_norm();
  if (!std::isfinite(nd) || nd > growth * nf) {
    correction = f;
    restart();
    return;
  }
  used_ = m;
}

} // namespace mesogran::fem
