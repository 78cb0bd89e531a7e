#include "apps/verify/case_tools.hpp"

#include <Eigen/Dense>
#include <chrono>
#include <cmath>
#include <cstdio>

namespace mesogran::app {

double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

double rel(double m, double e) {
  return e != 0 ? std::fabs(m - e) / std::fabs(e) : std::fabs(m);
}

std::string frac_label(double f) {
  char b[64];
  std::snprintf(b, sizeof b, "dt=%.4g dt_cr", f);
  return b;
}

dem::Simulation sphere_on_floor(double theta, double mu, double fraction, double mu_r) {
  dem::Simulation sim;
  sim.thickness = 0.04;
  const double r = kSphereRadius;
  sim.grains.add(0.0, r, r, 24000, dem::MassModel::kSphere, 0.04);
  dem::Wall floor;
  floor.name = "bottom";
  floor.axis = 1;
  floor.side = +1;
  floor.position = 0.0;
  floor.friction = mu;
  sim.walls.push_back(floor);
  sim.law.rolling.coefficient = mu_r;
  sim.gravity.magnitude = kGravity;
  sim.gravity.angle = theta;
  sim.timestep.fraction = fraction;
  sim.neighbor.sort_grains = false;
  const double kn = sim.law.normal.wall_stiffness(r);
  sim.grains.y[0] = r - sim.grains.m[0] * kGravity * std::cos(theta) / kn; // static overlap
  sim.initialize();
  return sim;
}

double fitted_acceleration(dem::Simulation& sim, double& max_x) {
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  max_x = 0;
  while (sim.time < 0.05) {
    const double t = sim.time, x = sim.grains.x[0];
    const Eigen::Vector3d phi(1, t, t * t);
    A += phi * phi.transpose();
    b += phi * x;
    max_x = std::max(max_x, std::fabs(x));
    sim.advance();
  }
  return 2.0 * A.ldlt().solve(b)(2);
}

} // namespace mesogran::app
