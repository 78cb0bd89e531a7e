#include "fem/collapse.hpp"

namespace mesogran::fem {

void CollapseDetector::add(double level, double u) {
  if (n_ == 0) first_u_ = u;
  prev_level_ = last_level_, prev_u_ = last_u_;
  last_level_ = level, last_u_ = u;
  ++n_;
  const double r = rate();
  if (std::isnan(r)) return;
  if (!(largest_rate_ >= r)) largest_rate_ = r, largest_rate_level_ = level;
  if (r >= threshold_ && std::isnan(first_mechanism_level_)) first_mechanism_level_ = level;
}

double CollapseDetector::rate() const {
  const double scale = scale_free_ ? last_u_ : first_u_;
  if (n_ < 2 || !(scale > 0) || last_level_ == prev_level_) return std::nan("");
  return last_level_ * (last_u_ - prev_u_) / ((last_level_ - prev_level_) * scale);
}

} // namespace mesogran::fem
