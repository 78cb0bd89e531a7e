// Reading a shear band off a field sampled along rows (fem/localisation.cpp on the biaxial
// test, fem/slope_localisation.cpp on the slope): the half-maximum width of one row's profile
// and the straight centre line through the rows' maxima.
#pragma once

#include <utility>
#include <vector>

namespace mesogran::fem {

// Width of the contiguous region around the largest value where the profile v(x) (x sorted)
// stays above half of it, interpolated linearly between samples, and where the maximum is;
// width -1 when the profile stays above half its maximum from side to side (no band).
std::pair<double, double> half_maximum_width(const std::vector<double>& x,
                                             const std::vector<double>& v);

// Least-squares line x = x0 + slope (y - y0) through the points (y[i], x[i]): {x0, y0, slope}
// with x0, y0 the means (slope 0 for fewer than two distinct y).
struct BandLine {
  double x0 = 0, y0 = 0, slope = 0;
};
BandLine fit_band_line(const std::vector<double>& y, const std::vector<double>& x);

// The band's width normal to itself from the median of the rows' widths along x and the run
// per unit rise of its centre line (the median times sin(angle)); widths not empty.
double normal_width(std::vector<double> widths, double slope);

// The band's angle to the horizontal (degrees) from its run per unit rise.
double band_angle_deg(double slope);

} // namespace mesogran::fem
