#include "analysis/geometry.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace mesogran::analysis {

namespace {

double cross(double ax, double ay, double bx, double by) {
  return ax * by - ay * bx;
}
// atan(k / 8), k = 0..8, from libm once.
struct AtanTable {
  double v[9];
  AtanTable() {
    for (int k = 0; k <= 8; ++k)
      v[k] = std::atan(k / 8.0);
  }
};
const AtanTable kAtan;

double angle(double ax, double ay, double bx, double by) {
  return atan2_fast(cross(ax, ay, bx, by), ax * bx + ay * by);
}

// Signed area of disc(0, r) n triangle(0, a, b) minus that of the sector spanned by a and b:
// zero when the segment ab misses the disc, so only the few edges that cut it cost anything.
double edge_correction(double ax, double ay, double bx, double by, double r) {
  const double dx = bx - ax, dy = by - ay;
  const double A = dx * dx + dy * dy;
  if (A <= 0) return 0;
  const double r2 = r * r;
  const double aa = ax * ax + ay * ay, bb = bx * bx + by * by;
  // Closest point of the segment to the centre.
  const double t0 = std::clamp(-(ax * dx + ay * dy) / A, 0.0, 1.0);
  const double qx = ax + t0 * dx, qy = ay + t0 * dy;
  if (qx * qx + qy * qy >= r2) return 0; // misses: triangle part = sector part
  const double sector = 0.5 * r2 * angle(ax, ay, bx, by);
  const double B = ax * dx + ay * dy, C = (std::sqrt(aa) - r) * (std::sqrt(aa) + r);
  const double root = std::sqrt(std::max(B * B - A * C, 0.0));
  const double t1 = (-B - root) / A, t2 = (-B + root) / A; // entry and exit along ab
  const bool a_in = aa < r2, b_in = bb < r2;
  double area;
  if (a_in && b_in) {
    area = 0.5 * cross(ax, ay, bx, by);
  } else if (a_in) {
    const double px = ax + t2 * dx, py = ay + t2 * dy;
    area = 0.5 * cross(ax, ay, px, py) + 0.5 * r2 * angle(px, py, bx, by);
  } else if (b_in) {
    const double px = ax + t1 * dx, py = ay + t1 * dy;
    area = 0.5 * r2 * angle(ax, ay, px, py) + 0.5 * cross(px, py, bx, by);
  } else {
    const double px = ax + t1 * dx, py = ay + t1 * dy, sx = ax + t2 * dx, sy = ay + t2 * dy;
    area = 0.5 * r2 * angle(ax, ay, px, py) + 0.5 * cross(px, py, sx, sy) +
           0.5 * r2 * angle(sx, sy, bx, by);
  }
  return area - sector;
}

} // namespace

double disc_polygon_area(double cx, double cy, double r, const double* x, const double* y,
                         std::size_t n) {
  // Fan of triangles (c, v_k, v_k+1): sum of disc n triangle. Written as sectors plus
  // corrections on the edges that cut the disc; the sectors add up to the angle the polygon
  // subtends at c: 2 pi inside, 0 outside, the interior angle at a vertex equal to c.
  const double r2 = r * r;
  double base = 0, corr = 0;
  bool at_vertex = false;
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t k1 = (k + 1) % n, k0 = (k + n - 1) % n;
    const double ax = x[k] - cx, ay = y[k] - cy, bx = x[k1] - cx, by = y[k1] - cy;
    if (ax == 0 && ay == 0) {
      at_vertex = true; // interior angle from the outgoing to the incoming edge, ccw
      const double px = x[k0] - cx, py = y[k0] - cy;
      double th = angle(bx, by, px, py);
      if (th < 0) th += 2 * std::numbers::pi;
      base += 0.5 * r2 * th;
      continue;
    }
    if (bx == 0 && by == 0) continue; // degenerate triangle: no area
    if (cross(ax, ay, bx, by) == 0 && ax * bx + ay * by < 0) {
      at_vertex = true; // the centre on this side: the polygon subtends pi there
      base += 0.5 * r2 * std::numbers::pi;
      continue;
    }
    corr += edge_correction(ax, ay, bx, by, r);
  }
  if (!at_vertex && point_in_polygon(cx, cy, x, y, n)) base = std::numbers::pi * r2;
  return base + corr;
}

double interior_angle(std::size_t k, const double* x, const double* y, std::size_t n) {
  const std::size_t k0 = (k + n - 1) % n, k1 = (k + 1) % n;
  const double th = angle(x[k1] - x[k], y[k1] - y[k], x[k0] - x[k], y[k0] - y[k]); // ccw
  return th < 0 ? th + 2 * std::numbers::pi : th;
}

void interior_angles(const double* x, const double* y, std::size_t n, double* out) {
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t k0 = k == 0 ? n - 1 : k - 1, k1 = k + 1 == n ? 0 : k + 1;
    const double th = angle(x[k1] - x[k], y[k1] - y[k], x[k0] - x[k], y[k0] - y[k]);
    out[k] = th < 0 ? th + 2 * std::numbers::pi : th;
  }
}

double disc_polygon_area_at_vertex(std::size_t k, double r, const double* x, const double* y,
                                   std::size_t n) {
  return disc_polygon_area_at_vertex(k, r, x, y, n, interior_angle(k, x, y, n));
}

double disc_polygon_area_at_vertex(std::size_t k, double r, const double* x, const double* y,
                                   std::size_t n, double interior) {
  const double cx = x[k], cy = y[k];
  double corr = 0;
  for (std::size_t q = 0; q < n; ++q) {
    if (q == k) continue;
    const std::size_t q1 = q + 1 == n ? 0 : q + 1;
    if (x[q] == cx && y[q] == cy) // the centre again (a member met twice): the general case
      return disc_polygon_area(cx, cy, r, x, y, n);
    if (q1 == k) continue;
    const double ax = x[q] - cx, ay = y[q] - cy, bx = x[q1] - cx, by = y[q1] - cy;
    // Most sides miss the disc: rule them out before anything costly.
    if (std::min(ax, bx) >= r || std::max(ax, bx) <= -r || std::min(ay, by) >= r ||
        std::max(ay, by) <= -r)
      continue;
    if (cross(ax, ay, bx, by) == 0 && ax * bx + ay * by < 0) // the centre on this side
      return disc_polygon_area(cx, cy, r, x, y, n);
    corr += edge_correction(ax, ay, bx, by, r);
  }
  return 0.5 * r * r * interior + corr;
}

double atan2_fast(double y, double x) {
  const double ax = std::fabs(x), ay = std::fabs(y);
  const double mx = std::max(ax, ay), mn = std::min(ax, ay);
  if (!(mx > 0) || !std::isfinite(mx)) return std::atan2(y, x);
  const double t = mn / mx; // [0, 1]
  const int k = static_cast<int>(t * 8 + 0.5);
  const double c = k / 8.0;
  // atan t = atan c + atan u with u = (t - c) / (1 + t c), |u| <= 1/16: the odd series to
  // u^13 leaves less than u^15 / 15 < 1e-19.
  const double u = (t - c) / (1 + t * c), z = u * u;
  const double p =
      1 + z * (-1.0 / 3 +
               z * (1.0 / 5 + z * (-1.0 / 7 + z * (1.0 / 9 + z * (-1.0 / 11 + z * (1.0 / 13))))));
  // Back to the octant of (x, y) by selects, not branches: the quadrants of the interior
  // angles are random, and mispredicted branches cost more than the series.
  double a = kAtan.v[k] + u * p;
  const bool steep = ay > ax, left = std::signbit(x);
  a = (steep ? std::numbers::pi / 2 : 0.0) + (steep ? -a : a);
  a = (left ? std::numbers::pi : 0.0) + (left ? -a : a);
  return std::copysign(a, y);
}

bool point_in_polygon(double px, double py, const double* x, const double* y, std::size_t n) {
  bool inside = false;
  for (std::size_t k = 0, m = n - 1; k < n; m = k++) {
    if ((y[k] > py) != (y[m] > py) && px < x[m] + (py - y[m]) * (x[k] - x[m]) / (y[k] - y[m]))
      inside = !inside;
  }
  return inside;
}

} // namespace mesogran::analysis
