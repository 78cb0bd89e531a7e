#include "analysis/meso.hpp"
#include "analysis/meso_records.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <type_traits>

#include "analysis/bursts.hpp"
#include "analysis/geometry.hpp"
#include "analysis/grain_stress.hpp"

// The increment between two snapshots: loop motion, meso-strain (3.26), stress increments and
// the second-order work of every form, with its residue.
namespace mesogran::analysis {

using namespace meso_detail;

namespace {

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

// The rattlers' part of the partition stresses at b (their loops of a, their contacts at b),
// kept sparse: a few hundred rattlers against tens of thousands of loops. slot[l] indexes
// weber and bagi for loop l (-1: no rattler).
struct RattlerPartition {
  std::vector<std::int32_t> slot;
  std::vector<Tensor2> weber, bagi; // sums of the rattlers' w and m tensors, N m
};
RattlerPartition rattler_partition(const MesoState& a, const LoopMotion& motion,
                                   const RecordsOf<IncrementRecord>& rec, const ContactIndex& idx) {
  const auto& cr = rec.contacts;
  const auto& gr = rec.grains;
  RattlerPartition rp{std::vector<std::int32_t>(a.loops.loops.size(), -1), {}, {}};
  auto& rattler_slot = rp.slot;
  auto& rattler_weber = rp.weber;
  auto& rattler_bagi = rp.bagi;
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
  return rp;
}

// The macro increment (stress and strain) of the sample from a to b: the walls' or the cell's,
// else the network boundary's (its strain the area-weighted meso-strain), given the sums
// net_deps = sum A deps, net_sig = sum of the grain stresses times t, net_area = sum A.
void macro_increment(MesoIncrement& r, const MesoState& a, const dem::Simulation& b,
                     const dem::ContactList& cb, const RecordsOf<IncrementRecord>& rec,
                     const Tensor2& net_deps, const Tensor2& net_sig, double net_area) {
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
}

} // namespace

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
  const RattlerPartition rattlers = rattler_partition(a, motion, rec, idx);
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
    if (const std::int32_t q = rattlers.slot[l]; q >= 0) {
      r.dsig_weber_part[l] += rattlers.weber[static_cast<std::size_t>(q)] * inv_at;
      r.dsig_bagi_part[l] += rattlers.bagi[static_cast<std::size_t>(q)] * inv_at;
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

  macro_increment(r, a, b, cb, rec, net_deps, net_sig, net_area);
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
