#include "fem/anderson.hpp"

#include <deal.II/lac/lapack_full_matrix.h>
#include <deal.II/lac/vector.h>

#include <cmath>

namespace mesogran::fem {

void AndersonMixer::restart() {
  dx_.clear(), df_.clear(), dxs_.clear(), dfs_.clear();
  used_ = 0;
}

void AndersonMixer::accelerate(const Vector& x, Vector& correction, double growth) {
  double fs = 0;
  accelerate(x, 0.0, correction, fs, 0.0, growth);
}

void AndersonMixer::accelerate(const Vector& x, double xs, Vector& correction, double& fs,
                               double weight, double growth) {
  used_ = 0;
  if (depth_ == 0) return;
  if (has_prev_) {
    Vector dx(x), df(correction);
    dx -= x_prev_, df -= f_prev_;
    if (dx_.size() == depth_) {
      dx_.erase(dx_.begin()), df_.erase(df_.begin());
      dxs_.erase(dxs_.begin()), dfs_.erase(dfs_.begin());
    }
    dx_.push_back(std::move(dx)), df_.push_back(std::move(df));
    dxs_.push_back(xs - xs_prev_), dfs_.push_back(fs - fs_prev_);
  }
  // f_prev_ is the plain f from here on
  x_prev_ = x, f_prev_ = correction, xs_prev_ = xs, fs_prev_ = fs, has_prev_ = true;
  const Vector& f = f_prev_;
  const double f_s = fs_prev_, w2 = weight * weight;
  const unsigned m = static_cast<unsigned>(df_.size());
  if (m == 0) return;
  // gamma = argmin |f - dF gamma| (the scalar part weighted), by the pseudo-inverse of the
  // small Gram matrix (the differences become nearly parallel as the iteration converges).
  dealii::LAPACKFullMatrix<double> gram(m, m);
  dealii::Vector<double> rhs(m), gamma(m);
  for (unsigned i = 0; i < m; ++i) {
    rhs(i) = df_[i] * f + w2 * dfs_[i] * f_s;
    for (unsigned j = 0; j <= i; ++j)
      gram(i, j) = gram(j, i) = df_[i] * df_[j] + w2 * dfs_[i] * dfs_[j];
  }
  if (!(gram(m - 1, m - 1) > 0) || !std::isfinite(gram(m - 1, m - 1))) {
    restart();
    return;
  }
  gram.compute_inverse_svd(1e-12); // singular values below 1e-12 x the largest dropped
  gram.vmult(gamma, rhs);
  double mixed_s = f_s;
  for (unsigned i = 0; i < m; ++i) {
    correction.add(-gamma(i), dx_[i]);
    correction.add(-gamma(i), df_[i]);
    mixed_s -= gamma(i) * (dxs_[i] + dfs_[i]);
  }
  const double nd = std::sqrt(correction.norm_sqr() + w2 * mixed_s * mixed_s);
  const double nf = std::sqrt(f.norm_sqr() + w2 * f_s * f_s);
  if (!std::isfinite(nd) || nd > growth * nf) {
    correction = f;
    restart();
    return;
  }
  fs = mixed_s;
  used_ = m;
}

} // namespace mesogran::fem
