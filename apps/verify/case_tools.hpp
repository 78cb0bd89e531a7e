// What the DEM verification cases share: timing, relative error, labels, and the sphere on a
// floor of cases c (incline) and j (rolling resistance).
#pragma once

#include <string>

#include "dem/simulation.hpp"

namespace mesogran::app {

// Monotonic seconds, for the run-time column.
double now_s();
// |m - e| / |e|, or |m| when e = 0.
double rel(double m, double e);
// "dt=F dt_cr".
std::string frac_label(double fraction);

// A sphere (r = 4 mm, 24,000 kg/m^3, thickness 0.04 m) resting at its static overlap on a floor
// of friction mu and rolling coefficient mu_r, gravity 9.81 tilted by theta (rad).
dem::Simulation sphere_on_floor(double theta, double mu, double fraction, double mu_r = 0.0);
inline constexpr double kSphereRadius = 4e-3, kGravity = 9.81;
// Runs the sphere for 0.05 s: the acceleration along x of the least-squares fit
// x = c0 + c1 t + c2 t^2, and the largest |x| reached.
double fitted_acceleration(dem::Simulation& sim, double& max_x);

} // namespace mesogran::app
