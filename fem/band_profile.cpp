#include "fem/band_profile.hpp"

#include <algorithm>
#include <cmath>

namespace mesogran::fem {

std::pair<double, double> half_maximum_width(const std::vector<double>& x,
                                             const std::vector<double>& v) {
  if (x.size() < 2) return {0, x.empty() ? 0.0 : x.front()};
  const std::size_t top = std::max_element(v.begin(), v.end()) - v.begin();
  const double half = 0.5 * v[top];
  if (!(half > 0)) return {0, x[top]};
  std::size_t l = top, r = top;
  while (l > 0 && v[l - 1] >= half)
    --l;
  while (r + 1 < x.size() && v[r + 1] >= half)
    ++r;
  if (l == 0 && r + 1 == x.size()) return {-1, x[top]};
  double left = x[l], right = x[r];
  if (l > 0) left = x[l - 1] + (half - v[l - 1]) / (v[l] - v[l - 1]) * (x[l] - x[l - 1]);
  if (r + 1 < x.size()) right = x[r] + (v[r] - half) / (v[r] - v[r + 1]) * (x[r + 1] - x[r]);
  return {right - left, x[top]};
}

BandLine fit_band_line(const std::vector<double>& y, const std::vector<double>& x) {
  BandLine line;
  if (y.empty()) return line;
  const double n = static_cast<double>(y.size());
  for (std::size_t i = 0; i < y.size(); ++i)
    line.y0 += y[i] / n, line.x0 += x[i] / n;
  double syy = 0, sxy = 0;
  for (std::size_t i = 0; i < y.size(); ++i)
    syy += (y[i] - line.y0) * (y[i] - line.y0), sxy += (y[i] - line.y0) * (x[i] - line.x0);
  line.slope = syy > 0 ? sxy / syy : 0.0;
  return line;
}

double normal_width(std::vector<double> widths, double slope) {
  std::nth_element(widths.begin(), widths.begin() + widths.size() / 2, widths.end());
  return widths[widths.size() / 2] / std::sqrt(1 + slope * slope);
}

double band_angle_deg(double slope) {
  return std::atan2(1.0, std::fabs(slope)) * 180.0 / 3.14159265358979323846;
}

} // namespace mesogran::fem
