// Grain storage as a structure of arrays: the force and integration loops stream
// through x, y, v, r contiguously, which is what makes them vectorisable and cache friendly.
#pragma once

#include <cstdint>
#include <vector>

namespace mesogran::dem {

// Degrees of freedom a grain may have blocked (bit mask).
enum BlockedDof : std::uint8_t {
  kFree = 0,
  kBlockX = 1,
  kBlockY = 2,
  kBlockRot = 4,
  kBlockAll = 7
};

// How a grain's mass and inertia follow from its radius (thesis §3.1).
enum class MassModel {
  kSphere, // quasi-2D: sphere mass 4/3 pi r^3 rho, J = 2/5 m r^2
  kDisc    // disc per out-of-plane thickness t: m = pi r^2 t rho, J = 1/2 m r^2
};

struct Grains {
  std::vector<double> x, y; // centre, m
  std::vector<double> vx,
      vy; // velocity at the last half step, m/s (fluctuating part in a deforming cell)
  std::vector<double> w;             // spin about the plane normal at the last half step, rad/s
  std::vector<double> theta;         // orientation, rad
  std::vector<double> r;             // radius, m
  std::vector<double> m, J;          // mass kg, moment of inertia kg m^2
  std::vector<double> inv_m, inv_J;  // derived from m, J: the integrator multiplies, never divides
  std::vector<double> fx, fy, tq;    // contact force N and torque N m of the current step
  std::vector<std::uint8_t> blocked; // BlockedDof mask
  std::vector<std::int64_t> id;      // stable identity across reordering

  std::size_t size() const { return x.size(); }
  // Appends a grain at rest; mass and inertia from the mass model, density rho and thickness t.
  void add(double x0, double y0, double radius, double rho, MassModel model, double thickness,
           std::uint8_t blocked_mask = kFree);
  // Recomputes m and J from r for every grain (after radius growth).
  void update_masses(double rho, MassModel model, double thickness);
  // Recomputes inv_m, inv_J from m, J (after changing masses by hand).
  void update_inverse_masses();
  // Reorders every array so that new index k holds old grain perm[k].
  void permute(const std::vector<std::uint32_t>& perm);
  // Index of the grain with identity gid, or -1.
  long find(std::int64_t gid) const;
};

// Mass of one grain of radius r.
double grain_mass(double r, double rho, MassModel model, double thickness);
// Moment of inertia about the plane normal.
double grain_inertia(double r, double mass, MassModel model);

} // namespace mesogran::dem
