// Exact plane geometry the meso-analysis needs: disc-polygon intersection areas (3.7, 3.12,
// 3.36) and point location in a loop polygon (rattlers inside a loop, 3.8, 3.10).
#pragma once

#include <cstddef>

namespace mesogran::analysis {

// Area of the disc (cx, cy, r) inside the counterclockwise polygon (x[k], y[k]), k < n, m^2.
// Vertices that coincide with the centre (the disc of a loop member) are handled exactly:
// such a vertex contributes its interior-angle sector.
double disc_polygon_area(double cx, double cy, double r, const double* x, const double* y,
                         std::size_t n);

// The same for the disc centred on vertex k of the polygon (a loop member), m^2: the sector
// of the interior angle at k plus corrections where other sides cut the disc.
double disc_polygon_area_at_vertex(std::size_t k, double r, const double* x, const double* y,
                                   std::size_t n);
// The same with the interior angle at k given (interior_angle), so that callers can compute
// the angles of many vertices in one independent, pipelined pass.
double disc_polygon_area_at_vertex(std::size_t k, double r, const double* x, const double* y,
                                   std::size_t n, double interior);
// Interior angle at vertex k of the counterclockwise polygon, in (0, 2 pi), rad.
double interior_angle(std::size_t k, const double* x, const double* y, std::size_t n);
// All n interior angles of the polygon into out.
void interior_angles(const double* x, const double* y, std::size_t n, double* out);

// atan2(y, x) without libm's rounding-mode guard: table of atan(k/8) and a 7-term series on
// the remainder; |error| < 1e-15 rad for finite arguments (libm for the rest).
double atan2_fast(double y, double x);

// Whether (px, py) lies inside the polygon (crossing rule; a point on an edge may go either way).
bool point_in_polygon(double px, double py, const double* x, const double* y, std::size_t n);

} // namespace mesogran::analysis
