// Reading a band off a field (fem/band_profile.hpp) on fields of known band: a profile whose
// half-maximum width is exact under linear interpolation, and synthetic bands of known angle
// and width with what throws the row measure on REV bands (a hot spot at a platen corner, noise).
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "fem/band_profile.hpp"

namespace {

using mesogran::fem::half_maximum_width;
using mesogran::fem::profile_band;
using mesogran::fem::ProfileBand;

constexpr double kPi = 3.14159265358979323846;
constexpr double kWidth = 0.05, kHeight = 0.1; // the biaxial sample's (m)

TEST(BandProfile, HalfMaximumOfATriangleIsExact) {
  std::vector<double> x, v;
  for (int i = -20; i <= 20; ++i)
    x.push_back(0.1 * i), v.push_back(std::max(0.0, 1 - std::fabs(0.1 * i) / 0.75));
  const auto [width, where] = half_maximum_width(x, v);
  EXPECT_NEAR(width, 0.75, 1e-12); // the triangle's half maximum lies between samples
  EXPECT_NEAR(where, 0.0, 1e-12);
  const auto flat = half_maximum_width(x, std::vector<double>(x.size(), 1.0));
  EXPECT_EQ(flat.first, -1); // above half from side to side: no band
}

struct Field {
  std::vector<double> x, y, g;
};

// A Gaussian band of full width at half maximum w through the sample's centre at angle deg
// (rising to the right or left), on a 20 x 40 mesh's 3 x 3 Gauss points, with a hot spot of
// twice the band's peak at the top-right corner and noise of 5 % of the peak.
Field band(double deg, bool right, double w, unsigned seed) {
  Field f;
  const double t = deg * kPi / 180, s = right ? 1.0 : -1.0;
  const double nx = -std::sin(t) * s, ny = std::cos(t);
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0, 0.05);
  const double gauss[3] = {0.5 - 0.5 * std::sqrt(0.6), 0.5, 0.5 + 0.5 * std::sqrt(0.6)};
  const double h = kWidth / 20;
  for (int i = 0; i < 20; ++i)
    for (int j = 0; j < 40; ++j)
      for (const double a : gauss)
        for (const double b : gauss) {
          const double x = (i + a) * h, y = (j + b) * h;
          const double d = (x - kWidth / 2) * nx + (y - kHeight / 2) * ny;
          const double r2 = (x - kWidth) * (x - kWidth) + (y - kHeight) * (y - kHeight);
          const double g = std::exp(-4 * std::log(2.0) * d * d / (w * w)) +
                           2 * std::exp(-r2 / (0.004 * 0.004)) + noise(rng);
          f.x.push_back(x), f.y.push_back(y), f.g.push_back(g);
        }
  return f;
}

TEST(BandProfile, FindsTheAngleAndWidthOfASyntheticBand) {
  unsigned seed = 1;
  for (const double w : {0.008, 0.015, 0.02})
    for (const double deg : {40.0, 50.0, 60.0})
      for (const bool right : {true, false}) {
        const Field f = band(deg, right, w, seed++);
        const ProfileBand b = profile_band(f.x, f.y, f.g, kWidth, kHeight);
        SCOPED_TRACE(testing::Message() << "w " << w << " angle " << deg << " right " << right);
        // A wide band's strip mean is flat in the angle: 1.5 degrees off at 15-20 mm.
        EXPECT_NEAR(b.angle_deg, deg, 2.0);
        EXPECT_EQ(b.rises_right, right);
        // The bins (2.5 mm) widen the profile: 0.4-8.5 % here.
        EXPECT_GT(b.width, w);
        EXPECT_LT(b.width, 1.10 * w);
        EXPECT_NEAR(b.peak, 1.0, 0.1);
        EXPECT_LT(b.distance(kWidth / 2, kHeight / 2), 0.1 * w); // through the centre
      }
}

TEST(BandProfile, ADiffuseFieldHasNoBand) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  Field f;
  for (int k = 0; k < 7200; ++k) {
    const double x = kWidth * u(rng), y = kHeight * u(rng);
    f.x.push_back(x), f.y.push_back(y), f.g.push_back(1 + 0.2 * x / kWidth + 0.05 * u(rng));
  }
  EXPECT_LT(profile_band(f.x, f.y, f.g, kWidth, kHeight).width, 0);
}

} // namespace
