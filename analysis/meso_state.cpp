#include "analysis/meso.hpp"
#include "analysis/meso_records.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <type_traits>

#include "analysis/bursts.hpp"
#include "analysis/geometry.hpp"
#include "analysis/grain_stress.hpp"

// A snapshot's loops and their measures (chapter 3): geometry, porosities, energies and the
// grain-averaged, Weber, Bagi and partition meso-stresses.
namespace mesogran::analysis {

using namespace meso_detail;

namespace {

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

// Sizes the measures of nl loops with nv vertices in all. Sums start at zero; what each loop
// writes once is appended (no zero fill of megabytes that are overwritten at once), and Eigen
// types are left uninitialised by resize.
void size_measures(LoopMeasures& m, std::size_t nl, std::size_t nv) {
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
}

// Partition weights: how many loops each contact bounds and each grain belongs to. A disc met
// again along the same walk counts once: member marks the vertices that count.
struct PartitionWeights {
  std::vector<std::uint16_t> sides_of, loops_of; // per contact, per grain
  Buffer<char> member;                           // per vertex
};
PartitionWeights partition_weights(const LoopSet& L, std::size_t contacts, std::size_t grains) {
  const std::size_t nl = L.loops.size(), nv = L.vx.size();
  PartitionWeights w{std::vector<std::uint16_t>(contacts, 0), std::vector<std::uint16_t>(grains, 0),
                     Buffer<char>(nv)};
  auto& sides_of = w.sides_of;
  auto& loops_of = w.loops_of;
  auto& member = w.member;
  for (std::size_t l = 0; l < nl; ++l) {
    const std::size_t v0 = L.vertex_first[l], nk = L.vertices(l);
    for (std::size_t k = 0; k < nk; ++k) {
      if (const std::int32_t e = L.vedge[v0 + k]; e >= 0) ++sides_of[static_cast<std::size_t>(e)];
      const std::int32_t gi = L.vgrain[v0 + k];
      member[v0 + k] = gi >= 0 && !repeated_disc(L, v0, k);
      if (member[v0 + k]) ++loops_of[static_cast<std::size_t>(gi)];
    }
  }
  return w;
}

// The per-loop pass: geometry, energies (3.11-3.16), the meso-stresses and the internal forces
// of each vertex.
void measure_loops(MesoState& s, const dem::Simulation& sim, const Records& rec,
                   const PartitionWeights& w) {
  const LoopSet& L = s.loops;
  LoopMeasures& m = s.m;
  const std::size_t nl = L.loops.size(), nv = L.vx.size();
  const auto& cr = rec.contacts;
  const auto& gr = rec.grains;
  const auto& sides_of = w.sides_of;
  const auto& loops_of = w.loops_of;
  const auto& member = w.member;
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
      if (!member[v0 + k]) continue; // a wall point, or the same disc met again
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
}

// Rattlers inside loops (3.8, 3.10, 3.13): the rattler centres (and their periodic images)
// on a grid of about a loop's size; each loop tests the few centres in the cells its box
// covers. Loops in index order, so a centre on a shared side goes to the first loop.
void place_rattlers(MesoState& s, const dem::Simulation& sim, const std::vector<double>& ek) {
  const dem::Grains& g = sim.grains;
  const LoopSet& L = s.loops;
  LoopMeasures& m = s.m;
  const std::size_t nl = L.loops.size();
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
}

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
  const auto& gr = rec.grains;
  s.grains.resize(n);
  for (std::size_t i = 0; i < n; ++i)
    s.grains[i] = {g.x[i], g.y[i], ek[i], gr[i].fx, gr[i].fy, g.theta[i], gr[i].tq};
  s.moment_sum = rec.moment_sum;

  LoopMeasures& m = s.m;
  const std::size_t nl = s.loops.loops.size();
  size_measures(m, nl, s.loops.vx.size());
  const PartitionWeights w = partition_weights(s.loops, c.size(), n);
  measure_loops(s, sim, rec, w);
  place_rattlers(s, sim, ek);
  add_rattler_stresses(s, rec, w.sides_of, w.loops_of, sim.thickness);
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

} // namespace mesogran::analysis
