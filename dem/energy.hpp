// Energy bookkeeping: the balance Ek + Ee + Dp + Dd + Dv - W = E0 must hold (thesis §3.1.3).
#pragma once

namespace mesogran::dem {

struct EnergyLedger {
  double kinetic = 0;      // translation + rotation at the last force time (3.9), J
  double elastic = 0;      // stored in contact springs (3.14) at the last measured step, J
  double plastic = 0;      // accumulated slip dissipation (3.17), J
  double damping = 0;      // accumulated Cundall local damping dissipation (2.29), J
  double viscous = 0;      // accumulated dashpot dissipation, J
  double rolling = 0;      // accumulated rolling-resistance dissipation, J
  double work_gravity = 0; // J
  double work_walls = 0;   // work of the walls on the grains, J
  double work_cell = 0;    // work of the deforming periodic cell, J
  double work_imposed = 0; // work of imposed grain velocities (blocked moving DOFs), J
  double initial = 0;      // Ek + Ee when bookkeeping started, J

  double external_work() const { return work_gravity + work_walls + work_cell + work_imposed; }
  double dissipated() const { return plastic + damping + viscous + rolling; }
  // Balance residual, J; zero up to O(dt^2) fluctuations when every exchange is accounted for.
  // Exact on measured steps (Simulation::advance(true)), when elastic is current.
  double residual() const { return kinetic + elastic + dissipated() - external_work() - initial; }
};

} // namespace mesogran::dem
