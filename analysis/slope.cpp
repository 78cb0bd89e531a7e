#include "analysis/slope.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace mesogran::analysis {

double disc_area_below(double r, double yc, double y) {
  const double h = std::clamp(y - yc, -r, r); // signed distance of the cut from the centre
  // Circular segment below the chord at height h: r^2 acos(-h/r) + h sqrt(r^2 - h^2).
  // (r - h)(r + h), not r^2 - h^2: FMA contraction would leave a residue at h = r.
  return r * r * std::acos(-h / r) + h * std::sqrt(std::max(0.0, (r - h) * (r + h)));
}

FreeSurface free_surface(const dem::Simulation& sim, double bottom, double x0, double x1) {
  const dem::Grains& g = sim.grains;
  FreeSurface s;
  s.bottom = s.fixed_top = bottom;
  if (g.size() == 0 || !(x1 > x0)) return s;
  double rmax = 0, dmean = 0;
  for (double r : g.r) {
    rmax = std::max(rmax, r);
    dmean += 2 * r;
  }
  dmean /= static_cast<double>(g.size());
  const int bins = std::max(1, static_cast<int>((x1 - x0) / (4 * rmax)));
  const double bw = (x1 - x0) / bins;
  auto bin_of = [&](std::size_t i) {
    return std::clamp(static_cast<int>((g.x[i] - x0) / bw), 0, bins - 1);
  };
  std::vector<double> top(static_cast<std::size_t>(bins), bottom);
  double fixed_top = bottom;
  for (std::size_t i = 0; i < g.size(); ++i) {
    auto& t = top[static_cast<std::size_t>(bin_of(i))];
    t = std::max(t, g.y[i] + g.r[i]);
    if (g.blocked[i] == dem::kBlockAll) fixed_top = std::max(fixed_top, g.y[i] + g.r[i]);
  }
  int filled = 0;
  for (double t : top)
    if (t > bottom) s.height += t - bottom, ++filled;
  s.height = filled ? s.height / filled : 0.0;
  double vs = 0, vb = 0;
  long ns = 0, nb = 0;
  for (std::size_t i = 0; i < g.size(); ++i) {
    if (g.blocked[i] == dem::kBlockAll) continue;
    const double v = std::hypot(g.vx[i], g.vy[i]);
    if (g.y[i] + g.r[i] > top[static_cast<std::size_t>(bin_of(i))] - dmean) vs += v, ++ns;
    if (g.y[i] - g.r[i] < fixed_top + dmean) vb += v, ++nb;
  }
  s.fixed_top = fixed_top;
  s.v_surface = ns ? vs / static_cast<double>(ns) : 0.0;
  s.v_bottom = nb ? vb / static_cast<double>(nb) : 0.0;
  return s;
}

InertialNumber slope_inertial_number(const FreeSurface& s, double porosity, double rho, double g,
                                     double d) {
  InertialNumber in;
  if (!(s.height > 0)) return in;
  in.pressure = (1.0 - porosity) * rho * g * s.height / 2.0;                        // (5.1)
  in.shear_rate = std::fabs(s.v_surface - s.v_bottom) / s.height;                   // (5.2)
  if (in.pressure > 0) in.value = in.shear_rate * d / std::sqrt(in.pressure / rho); // (2.5)
  return in;
}

double strip_porosity(const dem::Simulation& sim, double x0, double x1, double bottom, double top) {
  const dem::Grains& g = sim.grains;
  if (!(x1 > x0 && top > bottom)) return 0.0;
  double solid = 0;
  for (std::size_t i = 0; i < g.size(); ++i) {
    if (g.x[i] < x0 || g.x[i] >= x1) continue; // discs are counted whole across x by centre
    const double r = g.r[i];
    solid += disc_area_below(r, g.y[i], top) - disc_area_below(r, g.y[i], bottom);
  }
  return 1.0 - solid / ((x1 - x0) * (top - bottom)); // (5.4)
}

std::vector<DepthBin> depth_profile(const dem::Simulation& sim, const FreeSurface& s, double x0,
                                    double x1, int n, double rho, double g, double d) {
  const dem::Grains& gr = sim.grains;
  const double top = s.bottom + s.height;
  if (n < 1 || !(top > s.fixed_top) || !(x1 > x0)) return {};
  const double h = (top - s.fixed_top) / n;
  std::vector<DepthBin> b(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) {
    auto& L = b[static_cast<std::size_t>(k)];
    L.y0 = s.fixed_top + k * h;
    L.y1 = L.y0 + h;
    L.depth = top - 0.5 * (L.y0 + L.y1);
    L.porosity = strip_porosity(sim, x0, x1, L.y0, L.y1);
  }
  for (std::size_t i = 0; i < gr.size(); ++i) {
    if (gr.blocked[i] == dem::kBlockAll || gr.x[i] < x0 || gr.x[i] >= x1) continue;
    const int k = static_cast<int>(std::floor((gr.y[i] - s.fixed_top) / h));
    if (k < 0 || k >= n) continue;
    auto& L = b[static_cast<std::size_t>(k)];
    ++L.grains;
    L.speed += std::hypot(gr.vx[i], gr.vy[i]);
    L.vx += gr.vx[i];
  }
  double above = 0; // solid fraction integrated from the surface to the top of layer k, m
  for (int k = n - 1; k >= 0; --k) {
    auto& L = b[static_cast<std::size_t>(k)];
    if (L.grains) L.speed /= L.grains, L.vx /= L.grains;
    L.pressure = rho * g * (above + 0.5 * (1 - L.porosity) * h); // (5.1), local form
    above += (1 - L.porosity) * h;
  }
  for (int k = 0; k < n; ++k) { // (5.2), local form: centred differences, one-sided at the ends
    const int lo = std::max(0, k - 1), hi = std::min(n - 1, k + 1);
    auto& L = b[static_cast<std::size_t>(k)];
    if (hi > lo)
      L.shear_rate =
          std::fabs(b[static_cast<std::size_t>(hi)].speed - b[static_cast<std::size_t>(lo)].speed) /
          ((hi - lo) * h);
    if (L.pressure > 0) L.inertial = L.shear_rate * d / std::sqrt(L.pressure / rho); // (2.5)
  }
  return b;
}

namespace {
double median_of(std::vector<double> v) {
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  if (v.size() % 2 == 1) return *mid;
  return 0.5 * (*mid + *std::max_element(v.begin(), mid));
}
} // namespace

double transition_angle(const std::vector<double>& angle, const std::vector<double>& inertial,
                        double threshold, double window) {
  const std::size_t n = std::min(angle.size(), inertial.size());
  std::vector<double> w;
  for (std::size_t k = 0, end = 0; k < n; ++k) {
    if (angle[n - 1] < angle[k] + window) break; // no full window left
    end = std::max(end, k);
    if (!(inertial[k] > threshold)) continue; // the transition starts at a row above it
    while (end + 1 < n && angle[end + 1] <= angle[k] + window)
      ++end;
    w.assign(inertial.begin() + static_cast<std::ptrdiff_t>(k),
             inertial.begin() + static_cast<std::ptrdiff_t>(end) + 1);
    if (median_of(w) > threshold) return angle[k];
  }
  return NAN;
}

double quasi_static_inertial(const std::vector<double>& angle, const std::vector<double>& inertial,
                             double up_to) {
  double worst = NAN;
  const std::size_t n = std::min(angle.size(), inertial.size());
  for (int d = 0; d < static_cast<int>(std::ceil(up_to)); ++d) {
    std::vector<double> band;
    for (std::size_t k = 0; k < n; ++k)
      if (angle[k] >= d && angle[k] < std::min<double>(d + 1, up_to)) band.push_back(inertial[k]);
    if (!band.empty())
      worst = std::isnan(worst) ? median_of(band) : std::max(worst, median_of(band));
  }
  return worst;
}

} // namespace mesogran::analysis
