// Grain loops (thesis §2.3.1, Fig. 2.8): the faces of the contact network drawn through the
// grain centres. Each directed contact edge bounds exactly one face; walking from an edge
// (n-1, n) to the neighbour n+1 of n that makes the smallest turn gives the unique partition.
// Walls take part (Fig. 2.8b): a wall is a chain of nodes at its contact points, so that a
// loop closed by a wall has the wall's segment as one side; it counts as one member of the
// loop. Rattlers (fewer than two contacts) are pruned iteratively, dangling chains with them.
#pragma once

#include <Eigen/Dense>
#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include "dem/contacts.hpp"
#include "dem/simulation.hpp"

namespace mesogran::analysis {

// An allocator whose value-initialisation is default-initialisation: resize() leaves trivial
// elements unset, for buffers sized to a bound and then written once (the zero fill of a
// plain vector costs more than the writes).
template <class T> struct DefaultInitAllocator : std::allocator<T> {
  template <class U> struct rebind { using other = DefaultInitAllocator<U>; };
  using std::allocator<T>::allocator;
  template <class U> void construct(U* p) noexcept { ::new (static_cast<void*>(p)) U; }
  template <class U, class... A> void construct(U* p, A&&... a) {
    ::new (static_cast<void*>(p)) U(std::forward<A>(a)...);
  }
};
template <class T> using Buffer = std::vector<T, DefaultInitAllocator<T>>;

struct GrainLoop {
  int walls = 0;         // wall sides in the loop (each counts as one member)
  int order = 0;         // members: grains + walls (L3, L4, L5, L6+)
  double area = 0;       // m^2, polygon through the centres and wall points (3.6)
  std::uint64_t key = 0; // identity over time: a hash of the set of grain ids and of walls
};

struct LoopSet {
  std::vector<GrainLoop> loops;
  long nodes = 0;      // grains kept after pruning + wall nodes
  long edges = 0;      // contacts between kept grains, grain-wall contacts, wall segments
  long components = 0; // connected components of the pruned graph
  long rattlers = 0;   // grains pruned (fewer than two contacts, iteratively)
  std::vector<std::int64_t> rattler_ids;   // their ids
  std::vector<std::int32_t> rattler_index; // their grain indices in the analysed state
  long count[4] = {0, 0, 0, 0};            // L3, L4, L5, L6+
  double enclosed_area = 0;                // sum of the loop areas, m^2

  // Polygons, flat (loop l: vertices vertex_first[l] .. vertex_first[l + 1]), counterclockwise.
  // Positions are unwrapped along the loop: the first vertex lies in the cell, the others
  // follow the branch vectors, so a loop across a periodic boundary stays one polygon.
  std::vector<std::uint32_t> vertex_first{0};
  Buffer<double> vx, vy;        // m
  Buffer<std::int32_t> vgrain;  // grain index in the analysed state, -1 for a wall point
  Buffer<std::int32_t> vwall;   // wall of a wall point (a corner: its first wall), else -1
  Buffer<std::int32_t> vwall2;  // second wall of a corner, else -1
  Buffer<std::int32_t> vanchor; // grain index whose wall contact a wall point is, else -1
  Buffer<std::int32_t> vedge;   // contact (ContactList index) of edge k -> k + 1, -1: wall
  std::size_t vertices(std::size_t l) const { return vertex_first[l + 1] - vertex_first[l]; }

  // Grain members of loop l, ids in walk order: member_id[member_first[l] .. member_first[l+1]).
  std::vector<std::uint32_t> member_first{0};
  std::vector<std::int64_t> member_id;
  std::size_t members(std::size_t l) const { return member_first[l + 1] - member_first[l]; }
};

// Well-mixed 64-bit hash of one value (splitmix64 finaliser): loop and rattler identities.
std::uint64_t identity_hash(std::uint64_t x);

// Loops of the current contact network (contacts with fn > 0). Periodic axes are followed
// through the branch vectors; faces that wind around a periodic axis are not loops.
LoopSet find_loops(const dem::Simulation& sim, const dem::ContactList& contacts);

} // namespace mesogran::analysis
