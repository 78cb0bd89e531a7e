#include "analysis/meso.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <type_traits>

#include "analysis/bursts.hpp"
#include "analysis/geometry.hpp"
#include "analysis/grain_stress.hpp"

namespace mesogran::analysis {

namespace {

constexpr double kPi = std::numbers::pi;

Tensor2 sym(const Tensor2& a) {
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

std::vector<std::size_t> index_of_id(const dem::Grains& g) {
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
Box find_box(const dem::Simulation& sim) {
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
bool macro_stress(const dem::Simulation& sim, const dem::ContactList& c, const Tensor2& moment_sum,
                  Tensor2& s, Eigen::Vector2d& box) {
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
Eigen::Vector2d image_of(const dem::Cell& cell, const Eigen::Vector2d& shift) {
  if (cell.periodic_x && cell.periodic_y) {
    const Eigen::Vector2d k = cell.h.inverse() * shift;
    return {std::round(k.x()), std::round(k.y())};
  }
  return {cell.periodic_x ? std::round(shift.x() / cell.h(0, 0)) : 0.0,
          cell.periodic_y ? std::round(shift.y() / cell.h(1, 1)) : 0.0};
}

Eigen::Vector2d wrap(const dem::Cell& cell, Eigen::Vector2d p) {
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
[[gnu::noinline]] void store_stresses(LoopMeasures& m, std::size_t l, const double* grain,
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

// The partition stresses' share of what lies off the loops' sides and members: a placed
// rattler's sigma_p V_p, and each contact that bounds no loop, split between its placed
// rattlers, go to the rattler's loop; what is left is kept as unassigned.
void add_rattler_stresses(MesoState& s, const Records& rec,
                          const std::vector<std::uint16_t>& sides_of,
                          const std::vector<std::uint16_t>& loops_of, double t) {
  LoopMeasures& m = s.m;
  std::vector<std::int64_t> loop_of(loops_of.size(), -1);
  for (const auto& [i, l] : s.rattler_loop)
    loop_of[static_cast<std::size_t>(i)] = l;
  auto add = [&](std::vector<Tensor2>& sig, std::int64_t l, double w, double xx, double xy,
                 double yy) {
    const auto lu = static_cast<std::size_t>(l);
    sig[lu] += w / (m.area[lu] * t) * sym_tensor(xx, xy, yy);
  };
  for (std::size_t i = 0; i < loops_of.size(); ++i) {
    const GrainRecord& G = rec.grains[i];
    if (loop_of[i] >= 0)
      add(m.sigma_bagi_part, loop_of[i], 1.0, G.mxx, G.mxy, G.myy);
    else if (loops_of[i] == 0)
      s.bagi_unassigned += sym_tensor(G.mxx, G.mxy, G.myy);
  }
  for (std::size_t k = 0; k < sides_of.size(); ++k) {
    if (sides_of[k] > 0) continue;
    const ContactRecord& q = rec.contacts[k];
    const std::int64_t li = loop_of[q.i];
    const std::int64_t lj = q.j >= 0 ? loop_of[static_cast<std::size_t>(q.j)] : -1;
    const double w = (li >= 0 && lj >= 0) ? 0.5 : 1.0;
    if (li >= 0) add(m.sigma_weber_part, li, w, q.wxx, q.wxy, q.wyy);
    if (lj >= 0) add(m.sigma_weber_part, lj, w, q.wxx, q.wxy, q.wyy);
    if (li < 0 && lj < 0) s.weber_unassigned += sym_tensor(q.wxx, q.wxy, q.wyy);
  }
}

// Motion of the loops of state a to state b: vertex displacements and meso-strain (3.26).
class LoopMotion {
public:
  // Where each grain of a went: its index in b (-1: gone) and its displacement (a periodic
  // crossing undone). Per grain, so that a vertex reads one record, not four arrays.
  struct Grain {
    std::int64_t ib;
    double dx, dy; // m
  };
  LoopMotion(const MesoState& a, const dem::Simulation& b)
      : a_(a), b_(b), grain_(a.index_id.size()), dh_(b.cell.h - a.h), cell_a_(b.cell),
        periodic_(b.cell.periodic_x || b.cell.periodic_y) {
    cell_a_.h = a.h;
    const auto of_id = index_of_id(b.grains);
    for (std::size_t ia = 0; ia < grain_.size(); ++ia) {
      const auto id = static_cast<std::size_t>(a.index_id[ia]);
      const std::size_t i = id < of_id.size() ? of_id[id] : SIZE_MAX;
      if (i == SIZE_MAX) { // the grain left
        grain_[ia] = {-1, 0.0, 0.0};
        continue;
      }
      Eigen::Vector2d d(b.grains.x[i] - a.grains[ia].x, b.grains.y[i] - a.grains[ia].y);
      if (periodic_) d -= b.cell.h * image_of(b.cell, d); // crossed the boundary meanwhile
      grain_[ia] = {static_cast<std::int64_t>(i), d.x(), d.y()};
    }
  }
  const Grain& grain(std::size_t ia) const { return grain_[ia]; }
  // du: displacement of each vertex of loop l; ib: its grain index in b (-1: a wall point, or
  // a grain that is gone).
  void displacements(std::size_t l, std::vector<Eigen::Vector2d>& du, std::vector<long>& ib) const {
    const LoopSet& L = a_.loops;
    const std::size_t v0 = L.vertex_first[l], nk = L.vertices(l);
    du.resize(nk);
    ib.resize(nk);
    for (std::size_t k = 0; k < nk; ++k) {
      const std::int32_t gi = L.vgrain[v0 + k];
      du[k].setZero();
      ib[k] = -1;
      if (gi >= 0) {
        const Grain& G = grain_[static_cast<std::size_t>(gi)];
        if (G.ib < 0) continue;
        ib[k] = static_cast<long>(G.ib);
        du[k] = {G.dx, G.dy};
        if (periodic_) { // the image moves with the cell
          const MesoState::Grain& Ga = a_.grains[static_cast<std::size_t>(gi)];
          du[k] +=
              dh_ * image_of(cell_a_, Eigen::Vector2d(L.vx[v0 + k] - Ga.x, L.vy[v0 + k] - Ga.y));
        }
      } else {
        // A wall point is its grain's contact point: along the wall it moves with the grain
        // (a corner stays a corner), across with the wall.
        if (const std::int32_t g = L.vanchor[v0 + k]; g >= 0) {
          const Grain& G = grain_[static_cast<std::size_t>(g)];
          if (G.ib >= 0) du[k] = {G.dx, G.dy};
        }
        for (std::int32_t w : {L.vwall[v0 + k], L.vwall2[v0 + k]}) {
          if (w < 0) continue;
          const dem::Wall& wall = b_.walls[static_cast<std::size_t>(w)];
          du[k][wall.axis] = wall.position - a_.wall_position[static_cast<std::size_t>(w)];
        }
      }
    }
  }
  // (3.26), compression positive: minus the sum over sides of the mean displacement (x) n l
  // over the loop's area, symmetrised.
  Tensor2 strain(std::size_t l, const std::vector<Eigen::Vector2d>& du) const {
    const LoopSet& L = a_.loops;
    const std::size_t v0 = L.vertex_first[l], nk = L.vertices(l);
    double e00 = 0, e01 = 0, e10 = 0, e11 = 0;
    for (std::size_t k = 0; k < nk; ++k) {
      const std::size_t k1 = k + 1 == nk ? 0 : k + 1;
      const double nx = L.vy[v0 + k1] - L.vy[v0 + k], ny = L.vx[v0 + k] - L.vx[v0 + k1];
      const double ux = 0.5 * (du[k].x() + du[k1].x()), uy = 0.5 * (du[k].y() + du[k1].y());
      e00 += ux * nx, e01 += ux * ny, e10 += uy * nx, e11 += uy * ny;
    }
    const double A = a_.m.area[l];
    Tensor2 e;
    e << -e00 / A, -0.5 * (e01 + e10) / A, -0.5 * (e01 + e10) / A, -e11 / A;
    return e;
  }

private:
  const MesoState& a_;
  const dem::Simulation& b_;
  std::vector<Grain> grain_; // by grain index of a
  Tensor2 dh_;
  dem::Cell cell_a_;
  bool periodic_;
};

} // namespace

MesoState meso_state(const dem::Simulation& sim, const dem::ContactList& c, double loading) {
  const dem::Grains& g = sim.grains;
  const std::size_t n = g.size();
  MesoState s;
  s.step = sim.step;
  s.time = sim.time;
  s.loading = loading;
  s.loops = find_loops(sim, c);
  s.h = sim.cell.h;
  for (const dem::Wall& w : sim.walls)
    s.wall_position.push_back(w.position);
  s.index_id = g.id;
  const std::vector<double> ek = grain_kinetic_energies(g);
  const Records rec = make_records<ContactRecord>(g, c, ek);
  const auto& cr = rec.contacts;
  const auto& gr = rec.grains;
  s.grains.resize(n);
  for (std::size_t i = 0; i < n; ++i)
    s.grains[i] = {g.x[i], g.y[i], ek[i], gr[i].fx, gr[i].fy, g.theta[i], gr[i].tq};
  s.moment_sum = rec.moment_sum;

  const LoopSet& L = s.loops;
  LoopMeasures& m = s.m;
  const std::size_t nl = L.loops.size(), nv = L.vx.size();
  // Sums start at zero; what each loop writes once is appended (no zero fill of megabytes
  // that are overwritten at once), and Eigen types are left uninitialised by resize.
  for (auto* v : {&m.rattler_area, &m.ek_struct_eff, &m.ek_part_eff})
    v->assign(nl, 0.0);
  for (auto* v :
       {&m.area, &m.solid, &m.v_struct, &m.porosity_real, &m.porosity_eff, &m.ek_struct_real,
        &m.ek_part_real, &m.ee_struct, &m.ee_part, &m.dp_struct, &m.dp_part})
    v->resize(nl);
  m.rattlers.assign(nl, 0);
  m.sigma_grain.resize(nl);
  m.sigma_weber.resize(nl);
  m.sigma_bagi.resize(nl);
  m.sigma_weber_part.resize(nl);
  m.sigma_bagi_part.resize(nl);
  m.centroid.resize(nl);
  m.share.assign(nv, 0.0);
  m.f_internal.resize(nv);
  m.t_internal.resize(nv);
  m.side_loops.resize(nv);
  m.member_loops.assign(nv, 0);
  // Partition weights: how many loops each contact bounds and each grain belongs to.
  std::vector<std::uint16_t> sides_of(c.size(), 0), loops_of(n, 0);
  for (std::size_t l = 0; l < nl; ++l) {
    const std::size_t v0 = L.vertex_first[l], nk = L.vertices(l);
    for (std::size_t k = 0; k < nk; ++k) {
      if (const std::int32_t e = L.vedge[v0 + k]; e >= 0) ++sides_of[static_cast<std::size_t>(e)];
      const std::int32_t gi = L.vgrain[v0 + k];
      if (gi >= 0 && !repeated_disc(L, v0, k)) ++loops_of[static_cast<std::size_t>(gi)];
    }
  }
  const double t = sim.thickness;
  Buffer<double> interior(nv); // every vertex's angle first: independent, pipelined
  for (std::size_t l = 0; l < nl; ++l) {
    const std::size_t v0 = L.vertex_first[l];
    interior_angles(L.vx.data() + v0, L.vy.data() + v0, L.vertices(l), interior.data() + v0);
  }
  for (std::size_t l = 0; l < nl; ++l) {
    const std::size_t v0 = L.vertex_first[l], v1 = L.vertex_first[l + 1], nk = v1 - v0;
    const double* px = L.vx.data() + v0;
    const double* py = L.vy.data() + v0;
    const double A = L.loops[l].area;
    m.area[l] = A;
    double cx = 0, cy = 0;
    double grain[3] = {0, 0, 0}, bagi[3] = {0, 0, 0}, weber[3] = {0, 0, 0}; // xx, xy, yy
    double weber_part[3] = {0, 0, 0}, bagi_part[3] = {0, 0, 0};
    double outer = 0, ee = 0, dp = 0, solid = 0, ek_real = 0, ek_part = 0;
    Eigen::Vector2d f_carry = Eigen::Vector2d::Zero(); // the last side's force on vertex k
    double t_carry = 0;                                // and its torque
    for (std::size_t k = 0; k < nk; ++k) {
      const std::size_t k1 = k + 1 == nk ? 0 : k + 1;
      const double crs = px[k] * py[k1] - px[k1] * py[k];
      cx += (px[k] + px[k1]) * crs;
      cy += (py[k] + py[k1]) * crs;
      const std::int32_t gi = L.vgrain[v0 + k];
      Eigen::Vector2d f_here = Eigen::Vector2d::Zero(), f_next = Eigen::Vector2d::Zero();
      double t_here = 0, t_next = 0, side_share = 0;
      std::uint16_t side_count = 0;
      if (const std::int32_t e = L.vedge[v0 + k]; e >= 0) {
        const ContactRecord& q = cr[static_cast<std::size_t>(e)];
        // The side's force on each of its grains: F on j, -F on i.
        // The orientation is random: arithmetic, not a mispredicted branch.
        const bool ik = q.i == static_cast<std::uint32_t>(gi);
        const bool ik1 = q.i == static_cast<std::uint32_t>(L.vgrain[v0 + k1]);
        const double sk = 1.0 - 2.0 * ik, sk1 = 1.0 - 2.0 * ik1;
        if (gi >= 0) f_here = sk * Eigen::Vector2d(q.fx, q.fy), t_here = ik ? q.ti : q.tj;
        if (L.vgrain[v0 + k1] >= 0)
          f_next = sk1 * Eigen::Vector2d(q.fx, q.fy), t_next = ik1 ? q.ti : q.tj;
        ee += q.ee; // (3.14), (3.15)
        dp += q.slip;
        weber[0] += q.wxx, weber[1] += q.wxy, weber[2] += q.wyy;
        side_count = sides_of[static_cast<std::size_t>(e)];
        side_share = 1.0 / side_count;
        weber_part[0] += side_share * q.wxx, weber_part[1] += side_share * q.wxy;
        weber_part[2] += side_share * q.wyy;
      }
      // Vertex k gets sides k - 1 and k; each vertex is written once (vertex 0 is closed
      // after the loop), so the array needs no zero fill.
      m.f_internal[v0 + k] = f_carry + f_here;
      m.t_internal[v0 + k] = t_carry + t_here;
      m.side_loops[v0 + k] = static_cast<std::uint8_t>(std::min<std::uint16_t>(side_count, 255));
      f_carry = f_next;
      t_carry = t_next;
      if (gi < 0) continue;
      if (repeated_disc(L, v0, k)) continue; // the same disc met again is counted once
      const GrainRecord& G = gr[static_cast<std::size_t>(gi)];
      const double disc = kPi * G.r * G.r;
      const double inside = disc_polygon_area_at_vertex(k, G.r, px, py, nk, interior[v0 + k]);
      const double share = inside / disc;
      m.share[v0 + k] = share;
      solid += inside;
      outer += disc - inside;
      ek_real += G.ek;         // (3.11)
      ek_part += share * G.ek; // (3.12), share of the grain as the text defines it
      grain[0] += share * G.mxx, grain[1] += share * G.mxy, grain[2] += share * G.myy; // (3.36)
      bagi[0] += G.mxx, bagi[1] += G.mxy, bagi[2] += G.myy; // (3.41): all member contacts
      const double ms = 1.0 / loops_of[static_cast<std::size_t>(gi)];
      m.member_loops[v0 + k] = static_cast<std::uint8_t>(
          std::min<std::uint16_t>(loops_of[static_cast<std::size_t>(gi)], 255));
      bagi_part[0] += ms * G.mxx, bagi_part[1] += ms * G.mxy, bagi_part[2] += ms * G.myy;
    }
    const double V = A + outer, inv_at = 1.0 / (A * t), inv_vt = 1.0 / (V * t);
    m.f_internal[v0] += f_carry;
    m.t_internal[v0] += t_carry;
    m.solid[l] = solid;
    m.ek_struct_real[l] = ek_real;
    m.ek_part_real[l] = ek_part;
    m.ee_struct[l] = ee;
    m.dp_struct[l] = dp;
    m.ee_part[l] = 0.5 * ee; // (3.16): each contact bounds two loops
    m.dp_part[l] = 0.5 * dp;
    m.v_struct[l] = V;
    store_stresses(m, l, grain, weber, bagi, weber_part, bagi_part, inv_at, inv_vt);
    m.centroid[l] = wrap(sim.cell, Eigen::Vector2d(cx, cy) / (6.0 * A));
    s.slip_in_loops += 0.5 * dp;
  }

  // Rattlers inside loops (3.8, 3.10, 3.13): the rattler centres (and their periodic images)
  // on a grid of about a loop's size; each loop tests the few centres in the cells its box
  // covers. Loops in index order, so a centre on a shared side goes to the first loop.
  if (nl > 0 && !L.rattler_ids.empty()) {
    struct Centre {
      double x, y;
      std::uint32_t rattler;
    };
    std::vector<Centre> pts;
    const bool px_ = sim.cell.periodic_x, py_ = sim.cell.periodic_y;
    for (std::size_t q = 0; q < L.rattler_ids.size(); ++q) {
      const auto i = static_cast<std::size_t>(L.rattler_index[q]);
      for (int ix = px_ ? -1 : 0; ix <= (px_ ? 1 : 0); ++ix)
        for (int iy = py_ ? -1 : 0; iy <= (py_ ? 1 : 0); ++iy) {
          const Eigen::Vector2d p =
              Eigen::Vector2d(g.x[i], g.y[i]) + sim.cell.h * Eigen::Vector2d(ix, iy);
          pts.push_back({p.x(), p.y(), static_cast<std::uint32_t>(q)});
        }
    }
    double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
    for (const Centre& p : pts)
      x0 = std::min(x0, p.x), x1 = std::max(x1, p.x), y0 = std::min(y0, p.y),
      y1 = std::max(y1, p.y);
    const double cell_size = 2.0 * std::sqrt(L.enclosed_area / static_cast<double>(nl));
    const auto nx = static_cast<long>(std::min(4096.0, std::floor((x1 - x0) / cell_size) + 1));
    const auto ny = static_cast<long>(std::min(4096.0, std::floor((y1 - y0) / cell_size) + 1));
    const double sx = (x1 - x0) / static_cast<double>(nx) + 1e-300,
                 sy = (y1 - y0) / static_cast<double>(ny) + 1e-300;
    auto bin = [](double v, double o, double sz, long nb) {
      return std::clamp(static_cast<long>(std::floor((v - o) / sz)), -1L, nb);
    };
    auto cell_of = [&](const Centre& p) {
      return static_cast<std::size_t>(std::clamp(bin(p.y, y0, sy, ny), 0L, ny - 1) * nx +
                                      std::clamp(bin(p.x, x0, sx, nx), 0L, nx - 1));
    };
    std::vector<std::uint32_t> first(static_cast<std::size_t>(nx * ny) + 1, 0), items(pts.size());
    for (const Centre& p : pts)
      ++first[cell_of(p) + 1];
    for (std::size_t b = 0; b + 1 < first.size(); ++b)
      first[b + 1] += first[b];
    {
      std::vector<std::uint32_t> fill(first.begin(), first.end() - 1);
      for (std::size_t k = 0; k < pts.size(); ++k)
        items[fill[cell_of(pts[k])]++] = static_cast<std::uint32_t>(k);
    }
    std::vector<char> placed(L.rattler_ids.size(), 0);
    for (std::size_t l = 0; l < nl; ++l) {
      const std::size_t v0 = L.vertex_first[l], nk = L.vertices(l);
      double a0 = 1e300, a1 = -1e300, b0 = 1e300, b1 = -1e300;
      for (std::size_t v = v0; v < v0 + nk; ++v)
        a0 = std::min(a0, L.vx[v]), a1 = std::max(a1, L.vx[v]), b0 = std::min(b0, L.vy[v]),
        b1 = std::max(b1, L.vy[v]);
      const long p0 = std::max(0L, bin(a0, x0, sx, nx)), p1 = std::min(nx - 1, bin(a1, x0, sx, nx));
      const long q0 = std::max(0L, bin(b0, y0, sy, ny)), q1 = std::min(ny - 1, bin(b1, y0, sy, ny));
      for (long q = q0; q <= q1; ++q)
        for (long p = p0; p <= p1; ++p) {
          const auto cell = static_cast<std::size_t>(q * nx + p);
          for (std::uint32_t e = first[cell]; e < first[cell + 1]; ++e) {
            const Centre& pt = pts[items[e]];
            if (placed[pt.rattler]) continue;
            if (pt.x < a0 || pt.x > a1 || pt.y < b0 || pt.y > b1) continue;
            if (!point_in_polygon(pt.x, pt.y, L.vx.data() + v0, L.vy.data() + v0, nk)) continue;
            placed[pt.rattler] = 1;
            const auto i = static_cast<std::size_t>(L.rattler_index[pt.rattler]);
            s.rattler_loop.emplace_back(static_cast<std::int32_t>(i),
                                        static_cast<std::uint32_t>(l));
            m.rattlers[l] += 1;
            m.rattler_area[l] += kPi * g.r[i] * g.r[i]; // A_r of (3.8)
            m.ek_struct_eff[l] += ek[i];
            m.ek_part_eff[l] += ek[i];
          }
        }
    }
  }
  add_rattler_stresses(s, rec, sides_of, loops_of, t);
  for (std::size_t l = 0; l < nl; ++l) {
    const double A = m.area[l];
    m.porosity_real[l] = (A - m.solid[l]) / A;                    // (3.7)
    m.porosity_eff[l] = (A - m.solid[l] - m.rattler_area[l]) / A; // (3.8)
    m.ek_struct_eff[l] += m.ek_struct_real[l];                    // (3.10)
    m.ek_part_eff[l] += m.ek_part_real[l];                        // (3.13)
  }

  if (!macro_stress(sim, c, rec.moment_sum, s.macro_stress, s.box)) {
    Tensor2 sum = Tensor2::Zero(); // (3.38): the loops' partition of the stress
    double area = 0;
    for (std::size_t l = 0; l < nl; ++l)
      sum += m.area[l] * m.sigma_grain[l], area += m.area[l];
    s.macro_stress = area > 0 ? Tensor2(sum / area) : Tensor2::Zero();
  }
  s.slip_released = sim.slip_released;
  for (double d : c.slip)
    s.slip_total += d;
  return s;
}

MesoIncrement meso_increment(const MesoState& a, const dem::Simulation& b,
                             const dem::ContactList& cb) {
  const dem::Grains& g = b.grains;
  const std::size_t n = g.size();
  const LoopSet& L = a.loops;
  const LoopMeasures& m = a.m;
  const std::size_t nl = L.loops.size();
  MesoIncrement r;
  for (auto* v :
       {&r.deps, &r.dsig_grain, &r.dsig_weber, &r.dsig_bagi, &r.dsig_weber_part, &r.dsig_bagi_part})
    v->resize(nl); // each written once per loop, as are the scalars appended below
  for (auto* v : {&r.w2_grain, &r.w2_weber, &r.w2_bagi, &r.w2_weber_part, &r.w2_bagi_part,
                  &r.residue_weber, &r.residue_bagi})
    v->reserve(nl);
  const std::vector<double> ek = grain_kinetic_energies(g);
  const auto rec = make_records<IncrementRecord>(g, cb, ek);
  const auto& cr = rec.contacts;
  const auto& gr = rec.grains;
  const ContactIndex idx(cb, n);
  const double t = b.thickness, inv_t = 1.0 / t;

  const LoopMotion motion(a, b);
  // The rattlers' part of the partition stresses at b (their loops of a, their contacts at b),
  // kept sparse: a few hundred rattlers against tens of thousands of loops.
  std::vector<std::int32_t> rattler_slot(nl, -1);
  std::vector<Tensor2> rattler_weber, rattler_bagi;
  {
    std::vector<std::pair<std::int64_t, std::uint32_t>> in_b; // (grain index at b, loop)
    for (const auto& [ia, l] : a.rattler_loop)
      if (const auto i = motion.grain(static_cast<std::size_t>(ia)).ib; i >= 0)
        in_b.emplace_back(i, l);
    std::sort(in_b.begin(), in_b.end());
    auto loop_of = [&in_b](std::int64_t i) -> std::int64_t {
      const auto it = std::lower_bound(in_b.begin(), in_b.end(), std::make_pair(i, 0u));
      return it != in_b.end() && it->first == i ? static_cast<std::int64_t>(it->second) : -1;
    };
    for (const auto& [i, l] : in_b) {
      if (rattler_slot[l] < 0) {
        rattler_slot[l] = static_cast<std::int32_t>(rattler_weber.size());
        rattler_weber.push_back(Tensor2::Zero());
        rattler_bagi.push_back(Tensor2::Zero());
      }
      const auto slot = static_cast<std::size_t>(rattler_slot[l]);
      const GrainRecord& G = gr[static_cast<std::size_t>(i)];
      rattler_bagi[slot] += sym_tensor(G.mxx, G.mxy, G.myy);
      for (std::uint32_t e = idx.first[static_cast<std::size_t>(i)];
           e < idx.first[static_cast<std::size_t>(i) + 1]; ++e) {
        const IncrementRecord& q = cr[idx.entry[e].contact];
        const std::int32_t o = idx.entry[e].other;
        const double w = o >= 0 && loop_of(o) >= 0 ? 0.5 : 1.0;
        rattler_weber[slot] += w * sym_tensor(q.wxx, q.wxy, q.wyy);
      }
    }
  }
  std::vector<Eigen::Vector2d> du;     // displacement of each vertex of the loop
  std::vector<Eigen::Vector2d> f_in_b; // force of the loop's sides on each vertex's grain at b
  std::vector<double> t_in_b;          // and their torque
  std::vector<long> ib;                // grain index in b of each vertex, -1 for walls
  Tensor2 net_deps = Tensor2::Zero(), net_sig = Tensor2::Zero();
  double net_area = 0;
  for (std::size_t l = 0; l < nl; ++l) {
    const std::size_t v0 = L.vertex_first[l], nk = L.vertices(l);
    motion.displacements(l, du, ib);
    const Tensor2 deps = motion.strain(l, du);
    r.deps[l] = deps; // compression positive
    const double A = m.area[l], V = m.v_struct[l];

    // Stresses of b over the domains of a (3.39), and the member forces for (3.23).
    double grain[3] = {0, 0, 0}, bagi[3] = {0, 0, 0}, weber[3] = {0, 0, 0}; // xx, xy, yy
    double weber_part[3] = {0, 0, 0}, bagi_part[3] = {0, 0, 0};
    f_in_b.assign(nk, Eigen::Vector2d::Zero());
    t_in_b.assign(nk, 0.0);
    for (std::size_t k = 0; k < nk; ++k) {
      const std::size_t k1 = k + 1 == nk ? 0 : k + 1;
      if (L.vedge[v0 + k] < 0) continue;
      // The side's contact in b: between the same grains, or the same grain and wall.
      std::size_t gk = k, go = k1; // grain end and other end
      if (ib[k] < 0) std::swap(gk, go);
      if (ib[gk] < 0) continue;
      const std::int32_t partner =
          ib[go] >= 0 ? static_cast<std::int32_t>(ib[go]) : -1 - L.vwall[v0 + go];
      const long kb = idx.find(static_cast<std::size_t>(ib[gk]), partner);
      if (kb < 0) continue; // the contact opened: its side carries no force at b
      const IncrementRecord& q = cr[static_cast<std::size_t>(kb)];
      weber[0] += q.wxx, weber[1] += q.wxy, weber[2] += q.wyy;
      const double ss = 1.0 / m.side_loops[v0 + k];
      weber_part[0] += ss * q.wxx, weber_part[1] += ss * q.wxy, weber_part[2] += ss * q.wyy;
      const bool gk_is_i = q.i == static_cast<std::uint32_t>(ib[gk]);
      const double sk = gk_is_i ? -1.0 : 1.0; // F on j
      f_in_b[gk] += sk * Eigen::Vector2d(q.fx, q.fy);
      t_in_b[gk] += gk_is_i ? q.ti : q.tj;
      if (ib[go] >= 0) {
        f_in_b[go] -= sk * Eigen::Vector2d(q.fx, q.fy);
        t_in_b[go] += gk_is_i ? q.tj : q.ti;
      }
    }
    double dek = 0, w2_ext = 0;
    for (std::size_t k = 0; k < nk; ++k) {
      if (ib[k] < 0 || m.share[v0 + k] == 0.0) continue;
      const auto i = static_cast<std::size_t>(ib[k]);
      const GrainRecord& G = gr[i];
      const MesoState::Grain& Ga = a.grains[static_cast<std::size_t>(L.vgrain[v0 + k])];
      const double sh = m.share[v0 + k];
      grain[0] += sh * G.mxx, grain[1] += sh * G.mxy, grain[2] += sh * G.myy;
      bagi[0] += G.mxx, bagi[1] += G.mxy, bagi[2] += G.myy;
      const double ms = 1.0 / m.member_loops[v0 + k];
      bagi_part[0] += ms * G.mxx, bagi_part[1] += ms * G.mxy, bagi_part[2] += ms * G.myy;
      dek += G.ek - Ga.ek; // (3.9): translation and rotation
      // External force and moment on the member = total - internal sides, at a and at b.
      const Eigen::Vector2d fa = Eigen::Vector2d(Ga.fx, Ga.fy) - m.f_internal[v0 + k];
      const Eigen::Vector2d fb = Eigen::Vector2d(G.fx, G.fy) - f_in_b[k];
      const double ta = Ga.tq - m.t_internal[v0 + k], tb = G.tq - t_in_b[k];
      w2_ext += (fb - fa).dot(du[k]) + (tb - ta) * (G.theta - Ga.theta);
    }
    const double inv_vt = 1.0 / (V * t);
    r.dsig_grain[l] = sym_tensor(grain, 1.0 / (A * t)) - m.sigma_grain[l];
    r.dsig_weber[l] = sym_tensor(weber, inv_vt) - m.sigma_weber[l];
    r.dsig_bagi[l] = sym_tensor(bagi, inv_vt) - m.sigma_bagi[l];
    const double inv_at = 1.0 / (A * t);
    r.dsig_weber_part[l] = sym_tensor(weber_part, inv_at) - m.sigma_weber_part[l];
    r.dsig_bagi_part[l] = sym_tensor(bagi_part, inv_at) - m.sigma_bagi_part[l];
    if (const std::int32_t q = rattler_slot[l]; q >= 0) {
      r.dsig_weber_part[l] += rattler_weber[static_cast<std::size_t>(q)] * inv_at;
      r.dsig_bagi_part[l] += rattler_bagi[static_cast<std::size_t>(q)] * inv_at;
    }
    r.w2_weber_part.push_back(contract(r.dsig_weber_part[l], deps));
    r.w2_bagi_part.push_back(contract(r.dsig_bagi_part[l], deps));
    const double w2_weber = contract(r.dsig_weber[l], deps);
    const double w2_bagi = contract(r.dsig_bagi[l], deps);
    r.w2_grain.push_back(contract(r.dsig_grain[l], deps)); // (3.20)
    r.w2_weber.push_back(w2_weber);
    r.w2_bagi.push_back(w2_bagi);
    r.residue_weber.push_back(dek - 0.5 * (w2_ext - V * t * w2_weber)); // (3.23)
    r.residue_bagi.push_back(dek - 0.5 * (w2_ext - V * t * w2_bagi));
    net_deps += A * deps;
    net_sig += sym_tensor(grain, inv_t);
    net_area += A;
  }

  Tensor2 sb;
  Eigen::Vector2d box;
  if (macro_stress(b, cb, rec.moment_sum, sb, box)) {
    r.macro_dsig = sb - a.macro_stress;
    if (box.x() > 0 && a.box.x() > 0) {
      r.macro_deps.setZero();
      for (int k = 0; k < 2; ++k)
        r.macro_deps(k, k) = -std::log(box[k] / a.box[k]); // true strain, compression positive
    } else {
      r.macro_deps = -sym(b.cell.h * a.h.inverse() - Tensor2::Identity());
    }
  } else if (net_area > 0) { // the network boundary (its strain = the area-weighted meso-strain)
    r.macro_dsig = net_sig / net_area - a.macro_stress;
    r.macro_deps = net_deps / net_area;
  }
  r.w2_macro = contract(r.macro_dsig, r.macro_deps);
  return r;
}

std::vector<Tensor2> meso_strain(const MesoState& a, const dem::Simulation& b) {
  const LoopMotion motion(a, b);
  std::vector<Tensor2> out(a.loops.loops.size());
  std::vector<Eigen::Vector2d> du;
  std::vector<long> ib;
  for (std::size_t l = 0; l < out.size(); ++l) {
    motion.displacements(l, du, ib);
    out[l] = motion.strain(l, du);
  }
  return out;
}

} // namespace mesogran::analysis
