// Reading a shear band off a field sampled along rows (fem/localisation.cpp on the biaxial
// test, fem/slope_localisation.cpp on the slope): the half-maximum width of one row's profile
// and the straight centre line through the rows' maxima; and on a profile normal to the band
// (the biaxial test's REV bands, whose hot spot at a platen corner throws the rows).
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

// A band read across itself in a width x height sample with its corner at the origin.
struct ProfileBand {
  double angle_deg = 0;    // of the centre line to the horizontal, 15-75
  bool rises_right = true; // the line rises to the right (else to the left)
  double offset = 0;       // n . x on the line, n its unit normal (-sin a s, cos a), s = +-1
  double width = -1;       // m normal to the band; -1: no band (not half the peak both sides)
  double peak = 0;         // the profile's maximum
  double bin = 0;          // the profile's bin (m): a band under about two bins is not resolved
  // Distance (m) of the point (x, y) from the centre line.
  double distance(double x, double y) const;
};

// The band of the field g at the points (x, y): its centre line is the straight line at
// 15-75 degrees (steps of 0.5) along which g has the largest mean over the points within
// width / 20 of it, among the lines at least as long in the sample as its width (so that a
// corner's hot spot does not count); its profile is g averaged in bins of width / 20 of the
// distance from that line over the line's central 60 % (neither its ends at the sides nor a
// corner weigh in), and its width the profile's full width at half maximum. The three
// arrays are of one size, at least one point.
ProfileBand profile_band(const std::vector<double>& x, const std::vector<double>& y,
                         const std::vector<double>& g, double width, double height);

} // namespace mesogran::fem
