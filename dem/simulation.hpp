// One DEM system and its time loop. The physics lives in small free functions
// (forces, integrator, timestep, neighbor_list); Simulation only sequences them and
// keeps the bookkeeping that must survive a checkpoint.
#pragma once

#include <Eigen/Dense>
#include <cmath>
#include <vector>

#include "dem/cell.hpp"
#include "dem/contact/model.hpp"
#include "dem/energy.hpp"
#include "dem/forces.hpp"
#include "dem/grains.hpp"
#include "dem/integrator.hpp"
#include "dem/neighbor_list.hpp"
#include "dem/walls.hpp"

namespace mesogran::dem {

// Gravity of any direction, optionally rotating at constant rate (tilt test, §5.1).
struct Gravity {
  double magnitude = 0; // m/s^2
  double angle = 0;     // rad, from -y towards +x
  double rate = 0;      // rad/s
  double angle_max = 0; // rad, rotation stops there

  Eigen::Vector2d vector() const {
    return magnitude * Eigen::Vector2d(std::sin(angle), -std::cos(angle));
  }
  // Rotates by rate*dt, not beyond angle_max.
  void advance(double dt) {
    if (rate != 0)
      angle = rate > 0 ? std::min(angle + rate * dt, angle_max)
                       : std::max(angle + rate * dt, angle_max);
  }
};

struct TimeStepSettings {
  double fraction = 0.5;       // dt = fraction * dt_critical
  bool allow_unstable = false; // accept fraction > 1 (stability studies only)
  long update_interval = 100;  // steps between re-evaluations of dt_critical
};

struct Timers {
  double neighbors = 0, forces = 0, integration = 0, other = 0; // s
};

class Simulation {
public:
  Grains grains;
  std::vector<Wall> walls;
  Cell cell;
  ContactModel law;
  NeighborSettings neighbor;
  PairList pairs;
  Gravity gravity;
  TimeStepSettings timestep;
  double local_damping = 0.0;     // Cundall lambda_d (2.29)
  double thickness = 1.0;         // out-of-plane thickness for stresses (§3.1.2), m
  double max_overlap_ratio = 0.5; // blow-up threshold on delta / r
  double max_energy_error = 0.5;  // blow-up threshold on energy created / energy exchanged
  bool profile = false;           // time the phases of a step
  long diagnostics_interval = 10; // steps between measured steps (force sums, overlap check)
  int threads = 1; // OpenMP threads for forces and integration (results depend on it)

  EnergyLedger energy;
  // Slip dissipation held by contacts that ended since the last dem::reset_slip (the rest is
  // in pairs.slip and Wall::slip): what a per-contact account of (3.17) cannot attribute.
  double slip_released = 0;
  double time = 0;
  long step = 0;
  double dt = 0;
  double dt_critical = 0;
  ForceTally forces;            // of the last step
  IntegrationTally integration; // of the last step
  Timers timers;

  // Motion of the last step, needed for increments and trapezoidal work (restart state).
  double dt_move = 0;
  Eigen::Matrix2d L_move = Eigen::Matrix2d::Zero();
  Eigen::Matrix2d fabric_prev = Eigen::Matrix2d::Zero();
  std::vector<double> wall_force_prev;

  // Validates the set-up, builds neighbours and dt; throws InputError when grains overlap
  // by more than overlap_tolerance * r or a parameter is out of range.
  void initialize(double overlap_tolerance = 0.05);
  // One time step: forces at t, velocities to t+dt/2, positions to t+dt. With measure (and on
  // every diagnostics_interval-th step) the unbalanced force, contact counts and overlaps are
  // measured. Throws NumericalError on blow-up (NaN, overlap, energy created from nothing).
  void advance(bool measure = false);
  // Re-evaluates dt_critical and dt; throws NumericalError if dt exceeds it and it is not allowed.
  void update_timestep();
  // Starts the energy balance from the current state.
  void reset_energy();

  // Step of the last measured diagnostics (the step's index before it advanced).
  long measured_step = -1;
  // True when the step just taken measured its diagnostics (unbalanced force, contacts).
  bool last_step_measured() const { return measured_step == step - 1; }
  // Unbalanced force (2.30) of the last measured step.
  double unbalanced_force() const;
  // Extent of the domain along an axis: periodic cell, or distance between opposite walls.
  double extent(int axis) const;
  // Love-Weber stress of the last step (compression positive), over the domain area x thickness;
  // with the kinetic term sum m v'(x)v' when include_kinetic.
  Eigen::Matrix2d stress(bool include_kinetic = false) const;
  // Mean coordination 2 Nc / N of grains (wall contacts count once).
  double coordination() const;
  // Porosity of the domain: 1 - sum(pi r^2) / area.
  double porosity() const;
  // Index of the wall named name, or -1.
  int wall_index(const std::string& name) const;

private:
  struct StaticForces {
    ForceTally tally;               // measured, without motion (dt = 0)
    std::vector<double> wall_force; // normal force on each wall, N
  };
  // One force pass at the current positions, on copies of the state.
  StaticForces static_forces() const;
  void servo_walls();
  ForceScratch scratch_; // per-thread force buffers, reused every step
};

} // namespace mesogran::dem
