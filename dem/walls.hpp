// Rigid planar walls, axis aligned, each frictionless or frictional and controlled in
// position, velocity or stress (servo). Per grain-wall tangential state lives beside the wall.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "dem/contact/history.hpp"

namespace mesogran::dem {

// kFixed: at rest; kVelocity: moves at `velocity`; kPosition: moves towards
// `target_position` at up to `max_speed` and stops there; kStress: servo on `target_stress`.
enum class WallControl { kFixed, kVelocity, kStress, kPosition };

// The contact history (contact/history.hpp) has one value per candidate.
struct Wall : ContactHistory {
  std::string name;    // e.g. "left", "top"
  int axis = 0;        // 0: normal along x, 1: along y
  int side = +1;       // +1: grains lie on the + side (a bottom/left wall), -1: on the - side
  double position = 0; // m
  double velocity = 0; // m/s along the axis (half-step value)
  WallControl control = WallControl::kFixed;
  double target_stress = 0;   // Pa, compression positive (kStress)
  double target_position = 0; // m (kPosition)
  double servo_gain = 0.3;    // fraction of the stiffness-based correction applied per step
  double max_speed = 1.0;     // m/s cap of the servo velocity
  double friction = 0.0;      // mu = tan(phi) grain-wall

  // Filled by the force loop each step.
  double force_normal = 0;  // N pushed on the wall by the grains, along -side*axis (>= 0)
  double force_tangent = 0; // N along the wall
  double stiffness = 0;     // sum of kn of its contacts, N/m
  int n_contacts = 0;
  double stress = 0; // Pa, force_normal / (length * thickness)
  double length = 0; // m, current extent of the wall used for its stress

  double position_ref = 0;               // position at the last neighbour build, m
  std::vector<std::uint32_t> candidates; // grains within reach, rebuilt with the pair list
};

} // namespace mesogran::dem
