// Contact force evaluation: grain-grain pairs from the Verlet list and grain-wall contacts.
#pragma once

#include <vector>

#include "dem/cell.hpp"
#include "dem/contact/model.hpp"
#include "dem/grains.hpp"
#include "dem/neighbor_list.hpp"
#include "dem/walls.hpp"

namespace mesogran::dem {

// What one force pass measured, summed over contacts.
struct ForceTally {
  double plastic = 0;           // slip dissipation of this step (3.17), J
  double slip_released = 0;     // slip dissipation held by contacts that ended this step, J
  double viscous = 0;           // dashpot dissipation of this step, J
  double rolling = 0;           // rolling dissipation of this step, J
  double elastic = 0;           // stored elastic energy (3.14), J (pairs: measured steps only)
  double max_overlap_ratio = 0; // max delta / (2 r1 r2 / (r1 + r2)), delta / r at walls
  double sum_force = 0;         // sum of |F_c| over contacts, for the unbalanced force (2.30)
  long contacts = 0;            // grain-grain contacts
  long wall_contacts = 0;
  Eigen::Matrix2d fabric_stress = Eigen::Matrix2d::Zero(); // sum f (x) l over pair contacts, N m
};

// Row blocks and their window buffers, kept between steps so that the loop never allocates.
struct ForceScratch {
  int threads = 1;
  bool overwrite = false; // pair_forces sets g.fx, g.fy, g.tq instead of adding to them
  std::size_t min_block_grains = kMinBlockGrains; // block size (tests make more blocks)
  RowBlocks blocks;                               // of the pair list below (cached)
  std::vector<std::vector<double>> windows;       // fx, fy, tq of the partners beyond each block
  std::vector<ForceTally> tallies;                // one per block
  long key_builds = -1;                           // the pair list the blocks were made for
  std::size_t key_entries = 0, key_grains = 0;
  // Makes (or keeps) the blocks of pairs and sizes the windows.
  void partition(const PairList& pairs, std::size_t n);
};

// Adds grain-grain contact forces and torques to g.fx, g.fy, g.tq and updates contact state.
// dt is the step that led to the current positions (used for the tangential increment 2.14).
// Without measure, only the dissipation (and the fabric of a periodic cell) is tallied.
// Above 2,048 grains (with scratch) the rows are summed in fixed blocks (row_blocks), shared
// among scratch->threads OpenMP threads: the forces are the same for any thread count.
void pair_forces(Grains& g, PairList& pairs, const ContactModel& law, const Cell& cell, double dt,
                 ForceTally& tally, bool measure = true, ForceScratch* scratch = nullptr);

// Adds grain-wall forces and fills each wall's force, stiffness and contact count.
void wall_forces(Grains& g, std::vector<Wall>& walls, const ContactModel& law, double dt,
                 ForceTally& tally);

} // namespace mesogran::dem
