// Private to the meso-analysis's two files (meso_state.cpp: a snapshot's loops and measures;
// meso_increment.cpp: the W2 of an increment): contact and grain records packed for the
// per-loop passes, the macro stress of a state and periodic images.
#pragma once

#include <algorithm>
#include <cmath>
#include <numbers>
#include <type_traits>

#include "analysis/meso.hpp"

namespace mesogran::analysis::meso_detail {

inline constexpr double kPi = std::numbers::pi;

inline Tensor2 sym(const Tensor2& a) {
  return 0.5 * (a + a.transpose());
}

// The symmetric tensor of the components (xx, xy, yy) times a scale.
[[gnu::always_inline]] inline Tensor2 sym_tensor(const double* v, double scale) {
  Tensor2 out;
  out << v[0] * scale, v[1] * scale, v[1] * scale, v[2] * scale;
  return out;
}

// The symmetric tensor (xx, xy, yy).
inline Tensor2 sym_tensor(double xx, double xy, double yy) {
  Tensor2 out;
  out << xx, xy, xy, yy;
  return out;
}

// Contacts of each grain index in CSR form, for lookups by pair: partner and contact side by
// side, so that a lookup reads one short run of memory.
struct ContactIndex {
  struct Entry {
    std::int32_t other;    // partner grain index, or -1 - wall
    std::uint32_t contact; // ContactList index
  };
  std::vector<std::uint32_t> first;
  Buffer<Entry> entry;
  ContactIndex(const dem::ContactList& c, std::size_t n) : first(n + 1, 0) {
    for (std::size_t k = 0; k < c.size(); ++k) {
      ++first[c.i[k] + 1];
      if (c.j[k] >= 0) ++first[static_cast<std::size_t>(c.j[k]) + 1];
    }
    for (std::size_t i = 0; i < n; ++i)
      first[i + 1] += first[i];
    entry.resize(first[n]);
    std::vector<std::uint32_t> fill(first.begin(), first.end() - 1);
    for (std::size_t k = 0; k < c.size(); ++k) {
      entry[fill[c.i[k]]++] = {c.j[k], static_cast<std::uint32_t>(k)};
      if (c.j[k] >= 0)
        entry[fill[static_cast<std::size_t>(c.j[k])]++] = {static_cast<std::int32_t>(c.i[k]),
                                                           static_cast<std::uint32_t>(k)};
    }
  }
  // Contact between grain index a and partner b (grain index or -1 - wall), or -1.
  long find(std::size_t a, std::int32_t b) const {
    for (std::uint32_t q = first[a]; q < first[a + 1]; ++q)
      if (entry[q].other == b) return entry[q].contact;
    return -1;
  }
};

inline std::vector<std::size_t> index_of_id(const dem::Grains& g) {
  std::int64_t top = 0;
  for (auto id : g.id)
    top = std::max(top, id);
  std::vector<std::size_t> out(static_cast<std::size_t>(top) + 1, SIZE_MAX);
  for (std::size_t i = 0; i < g.size(); ++i)
    out[static_cast<std::size_t>(g.id[i])] = i;
  return out;
}

// Walls forming a box: indices of the low and high wall along each axis, or -1.
struct Box {
  int lo[2] = {-1, -1}, hi[2] = {-1, -1};
  bool complete() const { return lo[0] >= 0 && hi[0] >= 0 && lo[1] >= 0 && hi[1] >= 0; }
};
inline Box find_box(const dem::Simulation& sim) {
  Box b;
  for (std::size_t w = 0; w < sim.walls.size(); ++w) {
    const dem::Wall& wall = sim.walls[w];
    (wall.side > 0 ? b.lo : b.hi)[wall.axis] = static_cast<int>(w);
  }
  return b;
}

// Macro stress of a state: wall stresses for a box, Love-Weber over the cell for a fully
// periodic cell (moment_sum: sum of sym(sigma_p V_p)), else none (the caller falls back on
// the loops, 3.38). Compression positive.
inline bool macro_stress(const dem::Simulation& sim, const dem::ContactList& c,
                         const Tensor2& moment_sum, Tensor2& s, Eigen::Vector2d& box) {
  const Box b = find_box(sim);
  box.setZero();
  if (b.complete()) {
    double f[2] = {0, 0};
    for (std::size_t k = 0; k < c.size(); ++k)
      if (c.j[k] < 0) f[sim.walls[static_cast<std::size_t>(-1 - c.j[k])].axis] += c.fn[k];
    for (int a = 0; a < 2; ++a)
      box[a] = sim.walls[static_cast<std::size_t>(b.hi[a])].position -
               sim.walls[static_cast<std::size_t>(b.lo[a])].position;
    s.setZero();
    // Both walls of an axis carry the force: the mean of the two is half the sum.
    s(0, 0) = 0.5 * f[0] / (box[1] * sim.thickness);
    s(1, 1) = 0.5 * f[1] / (box[0] * sim.thickness);
    return true;
  }
  if (sim.cell.periodic_x && sim.cell.periodic_y) {
    s = moment_sum / (sim.cell.area() * sim.thickness);
    return true;
  }
  return false;
}

// Image of a loop vertex: which cell period separates it from its grain's centre.
inline Eigen::Vector2d image_of(const dem::Cell& cell, const Eigen::Vector2d& shift) {
  if (cell.periodic_x && cell.periodic_y) {
    const Eigen::Vector2d k = cell.h.inverse() * shift;
    return {std::round(k.x()), std::round(k.y())};
  }
  return {cell.periodic_x ? std::round(shift.x() / cell.h(0, 0)) : 0.0,
          cell.periodic_y ? std::round(shift.y() / cell.h(1, 1)) : 0.0};
}

inline Eigen::Vector2d wrap(const dem::Cell& cell, Eigen::Vector2d p) {
  if (cell.periodic_x && !cell.periodic_y) {
    const double w = cell.h(0, 0), o = cell.origin.x();
    p.x() = o + std::fmod(std::fmod(p.x() - o, w) + w, w);
  } else if (cell.periodic_x && cell.periodic_y) {
    Eigen::Vector2d s = cell.h.inverse() * (p - cell.origin);
    s = s.array() - s.array().floor();
    p = cell.origin + cell.h * s;
  }
  return p;
}

// What the per-loop passes read of a contact, packed in one cache line: the loops visit
// contacts in walk order, and eleven separate arrays would cost eleven misses per side.
struct ContactRecord {
  double fx, fy;        // force of i on j (or on the wall), N
  double wxx, wxy, wyy; // sym(F (x) l), the Love-Weber term of the branch (3.42), N m
  double ee;            // elastic energy (3.14), J
  double slip;          // slip dissipation (3.17), J
  double ti, tj;        // torque on i and on j, N m
  std::uint32_t i;      // first grain
  std::int32_t j;       // second grain, or -1 - wall
};

// What an increment reads of a contact at its end state: no energies, so that a record is
// 64 bytes (one cache line for the scattered reads of the sides).
struct IncrementRecord {
  double fx, fy, wxx, wxy, wyy, ti, tj; // as ContactRecord
  std::uint32_t i;
};

// What the per-loop passes read of a grain: radius, kinetic energy (3.9), sym(sigma_p V_p)
// (the moments of grain_stress_moments), total elastic contact force and torque.
struct GrainRecord {
  double r, ek, mxx, mxy, myy, fx, fy, tq, theta;
};

// Both kinds of records in one pass over the contacts (C = ContactRecord for a state's
// measures, with each contact's energies; IncrementRecord for an increment's end state).
template <class C> struct RecordsOf {
  Buffer<C> contacts; // written once each: no zero fill
  Buffer<GrainRecord> grains;
  Tensor2 moment_sum = Tensor2::Zero(); // sum of sym(sigma_p V_p) over the grains, N m
};
using Records = RecordsOf<ContactRecord>;
template <class C>
RecordsOf<C> make_records(const dem::Grains& g, const dem::ContactList& c,
                          const std::vector<double>& ek) {
  RecordsOf<C> out;
  out.grains.resize(g.size());
  for (std::size_t i = 0; i < g.size(); ++i)
    out.grains[i] = {g.r[i], ek[i], 0, 0, 0, 0, 0, 0, g.theta[i]};
  out.contacts.resize(c.size());
  double sxx = 0, sxy = 0, syy = 0;
  for (std::size_t k = 0; k < c.size(); ++k) {
    const double Fx = c.force_x(k), Fy = c.force_y(k), nx = c.nx[k], ny = c.ny[k];
    const double l = c.ai[k] + c.aj[k];
    const double txx = Fx * nx, txy = 0.5 * (Fx * ny + Fy * nx), tyy = Fy * ny; // sym(F (x) n)
    // (a_i n) x (-F) = -a_i ft on i, (-a_j n) x F = -a_j ft on j (as the force kernel).
    const double ti = -c.ai[k] * c.ft[k], tj = -c.aj[k] * c.ft[k];
    if constexpr (std::is_same_v<C, ContactRecord>) {
      const double ee = 0.5 * c.fn[k] * c.fn[k] / c.kn[k] + 0.5 * c.ft[k] * c.ft[k] / c.kt[k];
      out.contacts[k] = {Fx, Fy, l * txx, l * txy, l * tyy, ee, c.slip[k], ti, tj, c.i[k], c.j[k]};
    } else {
      out.contacts[k] = {Fx, Fy, l * txx, l * txy, l * tyy, ti, tj, c.i[k]};
    }
    // -(force on i) (x) (x_c - x_i) = F (x) a_i n, and F (x) a_j n for j: compression positive.
    GrainRecord& gi = out.grains[c.i[k]];
    gi.mxx += c.ai[k] * txx, gi.mxy += c.ai[k] * txy, gi.myy += c.ai[k] * tyy;
    gi.fx -= Fx, gi.fy -= Fy;
    gi.tq += ti;
    double a = c.ai[k];
    if (c.j[k] >= 0) {
      GrainRecord& gj = out.grains[static_cast<std::size_t>(c.j[k])];
      gj.mxx += c.aj[k] * txx, gj.mxy += c.aj[k] * txy, gj.myy += c.aj[k] * tyy;
      gj.fx += Fx, gj.fy += Fy;
      gj.tq += tj;
      a += c.aj[k];
    }
    sxx += a * txx, sxy += a * txy, syy += a * tyy;
  }
  out.moment_sum << sxx, sxy, sxy, syy;
  return out;
}

// (3.36), (3.42), (3.41) of loop l from their sums; kept out of line, as the state's per-loop
// pass runs short of registers with it inlined (measured: about 0.8 ms at 20,000 grains).
[[gnu::noinline]] inline void store_stresses(LoopMeasures& m, std::size_t l, const double* grain,
                                             const double* weber, const double* bagi,
                                             const double* weber_part, const double* bagi_part,
                                             double inv_at, double inv_vt) {
  m.sigma_grain[l] = sym_tensor(grain, inv_at);
  m.sigma_weber[l] = sym_tensor(weber, inv_vt);
  m.sigma_bagi[l] = sym_tensor(bagi, inv_vt);
  m.sigma_weber_part[l] = sym_tensor(weber_part, inv_at);
  m.sigma_bagi_part[l] = sym_tensor(bagi_part, inv_at);
}

// Whether vertex k of a loop repeats a disc met earlier along the walk (counted once).
inline bool repeated_disc(const LoopSet& L, std::size_t v0, std::size_t k) {
  const std::int32_t gi = L.vgrain[v0 + k];
  for (std::size_t q = 0; q < k; ++q)
    if (L.vgrain[v0 + q] == gi && L.vx[v0 + q] == L.vx[v0 + k] && L.vy[v0 + q] == L.vy[v0 + k])
      return true;
  return false;
}

} // namespace mesogran::analysis::meso_detail
