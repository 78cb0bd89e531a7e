// Meso quantities of grain loops (thesis chapter 3): porosity (3.6-3.8), kinetic (3.10-3.13),
// elastic (3.15, 3.16) and plastic (3.17) meso-energies, meso-stresses (3.36, 3.41, 3.42) of
// one state, and over an increment between two states the meso-strain (3.26), the
// second-order meso-works (3.20) and residues (3.23); their averages over a domain are in
// domain_stats.hpp.
//
// Conventions. Stresses and strains are positive in compression (as the scenes' macro
// measures), so W2 = dsigma : deps keeps its sign. Volumes are areas times the scene's
// thickness (quasi-2D, §3.1.2); a disc's share |V_p n Omega_l| / |V_p| is its area share.
#pragma once

#include <cmath>

#include <Eigen/Dense>
#include <array>
#include <cstdint>
#include <vector>

#include "analysis/loops.hpp"
#include "dem/contacts.hpp"
#include "dem/simulation.hpp"

namespace mesogran::analysis {

using Tensor2 = Eigen::Matrix2d;

// Per-loop measures of one state, structure of arrays indexed like LoopSet::loops.
struct LoopMeasures {
  std::vector<double> area;           // |Omega_l| (3.6), m^2: the partition domain
  std::vector<double> solid;          // sum over members of |disc n Omega_l|, m^2
  std::vector<double> rattler_area;   // sum of pi R^2 of the rattlers inside, m^2
  std::vector<int> rattlers;          // rattlers whose centre lies inside
  std::vector<double> v_struct;       // |V^struct| / thickness: loop + members' outer parts, m^2
  std::vector<double> porosity_real;  // (3.7)
  std::vector<double> porosity_eff;   // (3.8)
  std::vector<double> ek_struct_real; // (3.11), J
  std::vector<double> ek_struct_eff;  // (3.10), J
  std::vector<double> ek_part_real;   // (3.12), J
  std::vector<double> ek_part_eff;    // (3.13), J
  std::vector<double> ee_struct;      // (3.15), J: contacts that are sides of the loop
  std::vector<double> ee_part;        // (3.16), J
  std::vector<double> dp_struct;      // slip dissipation (3.17) of the loop's contacts, J
  std::vector<double> dp_part;        // its partition share (one half per contact), J
  std::vector<Tensor2> sigma_grain;   // grain-averaged meso-stress (3.36), Pa
  std::vector<Tensor2> sigma_weber;   // (3.42), Pa
  std::vector<Tensor2> sigma_bagi;    // (3.41), Pa
  // Partition (homogenised) forms of (3.42) and (3.41) over |Omega_l|: each contact's term
  // split between the loops it bounds, each member's sigma_p V_p between the loops it belongs
  // to, a rattler's with its contacts given to the loop holding its centre. Their
  // |Omega_l|-weighted sum is the Love-Weber stress of the packing (3.38), Pa.
  std::vector<Tensor2> sigma_weber_part, sigma_bagi_part;
  std::vector<Eigen::Vector2d> centroid;   // of the polygon, wrapped into the cell, m
  std::vector<double> share;               // per vertex: |V_p n Omega_l| / |V_p| (0: wall point)
  std::vector<Eigen::Vector2d> f_internal; // per vertex: force of the loop's sides on its grain, N
  std::vector<double> t_internal; // per vertex: torque of the loop's sides on its grain, N m
  // Partition weights per vertex, as counts (the share is 1 / count; 0: none): loops bounded by
  // side k -> k + 1, and loops the vertex's grain belongs to (0 for a repeat or a wall point).
  std::vector<std::uint8_t> side_loops, member_loops;
  std::size_t size() const { return area.size(); }
};

// Everything of one state that the per-loop measures and an increment from it need.
struct MesoState {
  long step = 0;
  double time = 0, loading = 0;
  LoopSet loops;
  LoopMeasures m;
  struct Grain {
    double x, y;   // centre, m
    double ek;     // kinetic energy (3.9), J
    double fx, fy; // total elastic contact force, N
    double theta;  // orientation, rad
    double tq;     // total elastic contact torque, N m
  };
  std::vector<Grain> grains;                     // by grain index of this state (LoopSet::vgrain)
  std::vector<std::int64_t> index_id;            // id of each grain index of this state
  std::vector<double> wall_position;             // m
  Tensor2 h = Tensor2::Identity();               // cell matrix
  Tensor2 macro_stress = Tensor2::Zero();        // Pa: walls for a box, cell for a periodic cell,
                                                 // else Love-Weber over the loops (3.38)
  Eigen::Vector2d box = Eigen::Vector2d::Zero(); // box widths from walls (m), 0 without walls
  double slip_released = 0; // J, slip of contacts that ended since the last reset (unattributed)
  double slip_total = 0;    // J, slip held by all current contacts
  double slip_in_loops = 0; // J, partition shares summed over the loops
  // Rattlers placed in a loop (grain index of this state, loop), for the partition stresses.
  std::vector<std::pair<std::int32_t, std::uint32_t>> rattler_loop;
  // What no loop took of the Love-Weber sum, N m: contacts that bound no loop and touch no
  // placed rattler (Weber), grains in no loop and not placed (Bagi).
  Tensor2 weber_unassigned = Tensor2::Zero(), bagi_unassigned = Tensor2::Zero();
  Tensor2 moment_sum = Tensor2::Zero(); // sum sym(sigma_p V_p) over all grains (Love-Weber), N m
};

// Loops and per-loop measures of the current state; loading = axial strain or slope angle.
MesoState meso_state(const dem::Simulation& sim, const dem::ContactList& contacts, double loading);

// Per-loop results of an increment from state a to the current state b (updated Lagrangian:
// the loops, domains and shares of a, the forces of b).
struct MesoIncrement {
  std::vector<Tensor2> deps;                              // meso-strain increment (3.26)
  std::vector<Tensor2> dsig_grain, dsig_weber, dsig_bagi; // (3.39)
  std::vector<Tensor2> dsig_weber_part, dsig_bagi_part;   // (3.39) of the partition forms
  std::vector<double> w2_grain, w2_weber, w2_bagi;        // (3.20), Pa
  std::vector<double> w2_weber_part, w2_bagi_part;        // (3.20) of the partition forms, Pa
  // (3.23), J: Delta E_c of the members (translation and rotation, 3.9) - 1/2 (W2_ext -
  // |V^struct| t W2), W2_ext with the members' external forces and moments.
  std::vector<double> residue_weber, residue_bagi;
  Tensor2 macro_deps = Tensor2::Zero(), macro_dsig = Tensor2::Zero();
  double w2_macro = 0; // Pa, from walls or cell (network boundary otherwise)
};
MesoIncrement meso_increment(const MesoState& a, const dem::Simulation& b,
                             const dem::ContactList& contacts_b);

// Meso-strain (3.26) of each loop of a from state a to state b, however far apart (the loops
// need not exist in b: their vertices follow their grains and walls). Compression positive.
std::vector<Tensor2> meso_strain(const MesoState& a, const dem::Simulation& b);

// Principal difference e_I - e_II of the symmetric part of a 2D tensor (the deviator of 4.1).
inline double deviator(const Tensor2& e) {
  return 2.0 * std::hypot(0.5 * (e(0, 0) - e(1, 1)), 0.5 * (e(0, 1) + e(1, 0)));
}

// Double contraction a : b.
inline double contract(const Tensor2& a, const Tensor2& b) {
  return (a.array() * b.array()).sum();
}

// Normalised second-order work ds : de / (|ds| |de|) in [-1, 1] (Frobenius norms; 0 when
// either increment vanishes): the cosine between the increments, as the continuum reports.
inline double normalised_w2(const Tensor2& ds, const Tensor2& de) {
  const double n = ds.norm() * de.norm();
  return n > 0 ? contract(ds, de) / n : 0.0;
}

} // namespace mesogran::analysis
