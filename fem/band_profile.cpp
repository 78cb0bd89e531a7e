#include "fem/band_profile.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace mesogran::fem {

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr int kBins = 20; // of the band's profile, across the sample's width

// The samples l..r around the largest value top that stay at or above half of it, and the
// interpolated crossings of half the maximum beside them (the end samples where none).
struct HalfSpan {
  std::size_t top = 0, l = 0, r = 0;
  double left = 0, right = 0;
};
HalfSpan half_span(const std::vector<double>& x, const std::vector<double>& v) {
  HalfSpan h;
  h.top = std::max_element(v.begin(), v.end()) - v.begin();
  const double half = 0.5 * v[h.top];
  h.l = h.r = h.top;
  while (h.l > 0 && v[h.l - 1] >= half)
    --h.l;
  while (h.r + 1 < x.size() && v[h.r + 1] >= half)
    ++h.r;
  const std::size_t l = h.l, r = h.r;
  h.left = x[l], h.right = x[r];
  if (l > 0) h.left = x[l - 1] + (half - v[l - 1]) / (v[l] - v[l - 1]) * (x[l] - x[l - 1]);
  if (r + 1 < x.size()) h.right = x[r] + (v[r] - half) / (v[r] - v[r + 1]) * (x[r + 1] - x[r]);
  return h;
}

// The line's unit direction and unit normal.
std::array<double, 4> line_axes(double angle_deg, bool rises_right) {
  const double t = angle_deg * kPi / 180.0, s = rises_right ? 1.0 : -1.0;
  return {{std::cos(t) * s, std::sin(t), -std::sin(t) * s, std::cos(t)}};
}
// The point's coordinate along the line of axes a, and across it.
double along(const std::array<double, 4>& a, double x, double y) {
  return x * a[0] + y * a[1];
}
double across(const std::array<double, 4>& a, double x, double y) {
  return x * a[2] + y * a[3];
}
} // namespace

std::pair<double, double> half_maximum_width(const std::vector<double>& x,
                                             const std::vector<double>& v) {
  if (x.size() < 2) return {0, x.empty() ? 0.0 : x.front()};
  const HalfSpan h = half_span(x, v);
  if (!(v[h.top] > 0)) return {0, x[h.top]};
  if (h.l == 0 && h.r + 1 == x.size()) return {-1, x[h.top]};
  return {h.right - h.left, x[h.top]};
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
  return std::atan2(1.0, std::fabs(slope)) * 180.0 / kPi;
}

double ProfileBand::distance(double x, double y) const {
  return std::fabs(across(line_axes(angle_deg, rises_right), x, y) - offset);
}

ProfileBand profile_band(const std::vector<double>& x, const std::vector<double>& y,
                         const std::vector<double>& g, double width, double height) {
  const std::size_t n = x.size();
  const double strip = 0.1 * width; // the strip's full width along a line
  const double fewest = 0.9 * static_cast<double>(n) * strip / height;
  ProfileBand band;
  band.bin = width / kBins;
  double best = -std::numeric_limits<double>::infinity();
  std::vector<std::pair<double, double>> d(n); // distance along the normal, g
  std::vector<double> sum(n + 1);
  for (int k = 0; k <= 120; ++k)
    for (const bool right : {true, false}) {
      const double deg = 15.0 + 0.5 * k;
      const auto a = line_axes(deg, right);
      for (std::size_t i = 0; i < n; ++i)
        d[i] = {across(a, x[i], y[i]), g[i]};
      std::sort(d.begin(), d.end());
      for (std::size_t i = 0; i < n; ++i)
        sum[i + 1] = sum[i] + d[i].second;
      const double lo = d.front().first, hi = d.back().first;
      for (int j = 0; j < 200; ++j) {
        const double c = lo + (hi - lo) * j / 199.0;
        const auto below = [](const std::pair<double, double>& p, double v) { return p.first < v; };
        const auto above = [](double v, const std::pair<double, double>& p) { return v < p.first; };
        const auto first = std::upper_bound(d.begin(), d.end(), c - strip / 2, above);
        const auto last = std::lower_bound(d.begin(), d.end(), c + strip / 2, below);
        const auto count = last - first;
        if (count <= 0 || static_cast<double>(count) < fewest) continue;
        const double mean =
            (sum[last - d.begin()] - sum[first - d.begin()]) / static_cast<double>(count);
        if (mean > best)
          best = mean, band.angle_deg = deg, band.rises_right = right, band.offset = c;
      }
    }
  if (best == -std::numeric_limits<double>::infinity()) return band;
  const auto a = line_axes(band.angle_deg, band.rises_right);
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (std::size_t i = 0; i < n; ++i)
    if (std::fabs(across(a, x[i], y[i]) - band.offset) < strip / 2) {
      const double s = along(a, x[i], y[i]);
      lo = std::min(lo, s), hi = std::max(hi, s);
    }
  std::array<double, kBins> total{}, count{};
  for (std::size_t i = 0; i < n; ++i) {
    const double s = along(a, x[i], y[i]);
    if (!(s > lo + 0.2 * (hi - lo) && s < hi - 0.2 * (hi - lo))) continue;
    const double bin = std::floor((across(a, x[i], y[i]) - band.offset) / band.bin + 0.5 * kBins);
    if (bin < 0 || bin >= kBins) continue;
    total[static_cast<int>(bin)] += g[i], count[static_cast<int>(bin)] += 1;
  }
  std::vector<double> centre, value;
  for (int b = 0; b < kBins; ++b)
    if (count[b] >= 3) {
      centre.push_back((b + 0.5 - 0.5 * kBins) * band.bin);
      value.push_back(total[b] / count[b]);
    }
  if (centre.size() < 3) return band;
  const HalfSpan h = half_span(centre, value);
  band.peak = value[h.top];
  if (band.peak > 0 && h.l > 0 && h.r + 1 < centre.size()) band.width = h.right - h.left;
  return band;
}

} // namespace mesogran::fem
