// Verlet pair list with skin, built on a cell grid, and the contact state stored beside it:
// entry k of the list holds the pair (i, j>i), the periodic image of j and the tangential
// displacement u_t of the contact (2.15). History survives rebuilds and grain reordering.
#pragma once

#include <Eigen/Dense>
#include <algorithm>
#include <cstdint>
#include <initializer_list>
#include <vector>

#include "dem/cell.hpp"
#include "dem/contact/history.hpp"
#include "dem/grains.hpp"
#include "dem/walls.hpp"

namespace mesogran::dem {

// The contact history (ut, slip, roll: contact/history.hpp) has one value per entry.
struct PairList : ContactHistory {
  std::vector<std::uint32_t> start; // CSR row offsets, size n+1
  std::vector<std::uint32_t> i;     // first grain of each entry (derived from start)
  std::vector<std::uint32_t> j;     // partner, j > i
  std::vector<std::int8_t> kx, ky;  // image of j: d = x_j - x_i + h (kx, ky)
  std::vector<double> harmonic;     // 2 r_i r_j / (r_i + r_j), m: k_n = E * harmonic (2.7)
  std::vector<double> x_ref, y_ref; // positions at the last build, for the skin criterion
  Eigen::Matrix2d h_ref = Eigen::Matrix2d::Identity();
  double skin = 0; // m
  long builds = 0;

  std::size_t size() const { return j.size(); }
};

struct NeighborSettings {
  double skin = 0;         // m, extra reach of the list beyond r_i + r_j
  bool sort_grains = true; // reorder grains along the grid at each build (cache locality)
};

// Rebuilds the pair list and the wall candidate lists, wrapping periodic positions and
// (optionally) reordering the grains; contact history is carried over.
void build_neighbors(Grains& g, std::vector<Wall>& walls, Cell& cell, PairList& pairs,
                     const NeighborSettings& settings);

// Branch vector x_j - x_i of list entry k (row i), with the periodic image of j.
inline Eigen::Vector2d branch_vector(const Grains& g, const PairList& pairs, const Cell& cell,
                                     std::size_t i, std::size_t k) {
  const std::uint32_t j = pairs.j[k];
  const double kx = pairs.kx[k], ky = pairs.ky[k];
  return {(g.x[j] - g.x[i]) + (cell.h(0, 0) * kx + cell.h(0, 1) * ky),
          (g.y[j] - g.y[i]) + (cell.h(1, 0) * kx + cell.h(1, 1) * ky)};
}

// Fixed blocks of consecutive rows, balanced by entry count; their number depends on the grain
// count only (row_block_count). Block b owns grains [first[b], first[b+1]); its partners beyond
// them lie in [first[b+1], first[b+1] + window[b]). Sums made block by block and combined in
// block order are the same for any thread count (a thread takes whole blocks).
struct RowBlocks {
  std::vector<std::size_t> first;  // size blocks + 1
  std::vector<std::size_t> window; // size blocks
  std::size_t blocks() const { return window.size(); }
};
// 1, 2, 4, 8, 12, 16, 24, ... 192 blocks of at least min_grains grains (even shares for common
// thread counts; a block's partners beyond it cost a window, a smaller block more of them).
inline constexpr std::size_t kMinBlockGrains = 2500;
std::size_t row_block_count(std::size_t n, std::size_t min_grains = kMinBlockGrains);
RowBlocks row_blocks(const PairList& pairs, std::size_t n,
                     std::size_t min_grains = kMinBlockGrains);
// Adds to the grains of block c the windows of the lower blocks that reach them, in block
// order. windows[b] holds into.size() fields of window[b] values each; into[f][i] is grain i.
void add_windows(const RowBlocks& blocks, std::size_t c,
                 const std::vector<std::vector<double>>& windows,
                 std::initializer_list<double*> into);
// OpenMP threads for a pass over the blocks: at most one per block.
inline int block_team(int threads, std::size_t blocks) {
  return std::max(1, std::min(threads, static_cast<int>(blocks)));
}

// Recomputes the derived per-pair data (first index, harmonic radii) from start, j and the grains.
void update_pair_geometry(const Grains& g, PairList& pairs);

// True when some pair may have come within contact range unseen since the last build;
// threads > 1 scans the grains in parallel (max reductions: same answer for any count).
bool needs_rebuild(const Grains& g, const std::vector<Wall>& walls, const Cell& cell,
                   const PairList& pairs, int threads = 1);

// Reference all-pairs search (O(n^2)), for tests: pairs (i<j) closer than r_i + r_j + skin.
std::vector<std::pair<std::uint32_t, std::uint32_t>>
brute_force_pairs(const Grains& g, const Cell& cell, double skin);

} // namespace mesogran::dem
