// Periodicity and deformation of the simulation domain. A box sample has no periodic
// axis; the tilt test's pbc sample is periodic along x; an REV is fully periodic and
// driven by an imposed velocity gradient L (h' = L h).
#pragma once

#include <Eigen/Dense>

namespace mesogran::dem {

struct Cell {
  bool periodic_x = false;
  bool periodic_y = false;
  Eigen::Vector2d origin = Eigen::Vector2d::Zero();
  Eigen::Matrix2d h = Eigen::Matrix2d::Identity(); // columns: cell edge vectors, m
  Eigen::Matrix2d L = Eigen::Matrix2d::Zero();     // imposed velocity gradient, 1/s

  bool any_periodic() const { return periodic_x || periodic_y; }
  bool deforming() const { return any_periodic() && !L.isZero(0.0); }
  // Area of the cell (fully periodic) in m^2.
  double area() const { return std::fabs(h.determinant()); }
  // Advances h by one step of the velocity gradient: h <- (I + dt L) h.
  void deform(double dt) { h = h + dt * L * h; }
  // Width of the cell perpendicular to edge `other` (0 or 1): the room for one bin stencil.
  double width(int axis) const { return area() / h.col(1 - axis).norm(); }
};

} // namespace mesogran::dem
