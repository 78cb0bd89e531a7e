// Collapse or stall of a load limit: a failed Newton solve at factor F is a collapse only if
// the structure was becoming a mechanism, its displacement growing without bound as F nears
// the limit. Non-associated Mohr-Coulomb can stall Newton short of that (docs/fem.md):
// reading its last converged F as a factor of safety, or as a failure load, would be wrong.
// Pure bookkeeping on the converged steps, so slope runs, resumes and unit tests share it.
#pragma once

#include <cmath>

namespace mesogran::fem {

// The relative displacement rate rho = F (du/dF) / u_1 over the last converged increment,
// u the control point's displacement magnitude and u_1 its value at the first converged step.
// On Griffiths & Lane's slope rho stays below 2 until F is within 2 % of collapse and
// exceeds 5,000 at the last converged step; a Newton stall shows rho ~ 0.5 (docs/fem.md).
// Scale-free (a growing load, where u grows with F from the start): rho = F (du/dF) / u, the
// slope d ln u / d ln F, 1 for an elastic response and unbounded at a mechanism.
class CollapseDetector {
public:
  // threshold: rho at or above which the last converged step counts as a mechanism.
  explicit CollapseDetector(double threshold = 10, bool scale_free = false)
      : threshold_(threshold), scale_free_(scale_free) {}
  // Records a converged step at factor level with control displacement magnitude u (m).
  void add(double level, double u);
  // rho of the last converged increment; NaN before two converged steps.
  double rate() const;
  // u of the last converged step over that of the first (NaN before one).
  double growth() const { return n_ > 0 ? last_u_ / first_u_ : std::nan(""); }
  // u of the last converged step, m (NaN before one).
  double last_displacement() const { return n_ > 0 ? last_u_ : std::nan(""); }
  // Whether the last converged step was on its way to a mechanism (rate() >= threshold).
  bool mechanism() const { return rate() >= threshold_; }
  // The factor of the first converged step whose rate reached the threshold (NaN: none). Under
  // finite strain a mechanism can form there and the structure stiffen again as its geometry
  // changes (docs/fem.md), so the last step's rate no longer tells.
  double first_mechanism_level() const { return first_mechanism_level_; }
  // The largest rate over the converged steps and the factor of its step (NaN before two).
  double largest_rate() const { return largest_rate_; }
  double largest_rate_level() const { return largest_rate_level_; }
  double threshold() const { return threshold_; }
  bool scale_free() const { return scale_free_; }

  // Every field with its name, for a checkpoint (read back by name).
  template <class S, class F> static void each(S& s, F&& f) {
    f("collapse_n", s.n_);
    f("collapse_first_u", s.first_u_);
    f("collapse_prev_level", s.prev_level_);
    f("collapse_prev_u", s.prev_u_);
    f("collapse_last_level", s.last_level_);
    f("collapse_last_u", s.last_u_);
    f("collapse_first_mechanism_level", s.first_mechanism_level_);
    f("collapse_largest_rate", s.largest_rate_);
    f("collapse_largest_rate_level", s.largest_rate_level_);
  }

private:
  double threshold_;
  bool scale_free_;
  long n_ = 0;
  double first_u_ = 0, prev_level_ = 0, prev_u_ = 0, last_level_ = 0, last_u_ = 0;
  double first_mechanism_level_ = std::nan(""), largest_rate_ = std::nan("");
  double largest_rate_level_ = std::nan("");
};

} // namespace mesogran::fem
