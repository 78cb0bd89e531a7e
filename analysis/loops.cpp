#include "analysis/loops.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <numeric>

#include "base/error.hpp"

namespace mesogran::analysis {

namespace {

// Half-edges in twin pairs (h, h ^ 1), one record each: what the face walk reads of a step.
struct HalfEdge {
  std::int32_t next;    // half-edge after this one around its face; -1 once walked
  std::int32_t from;    // node it leaves
  std::int32_t contact; // ContactList index, -1 for a wall segment
  std::int32_t to;      // node it enters
  double dx, dy;        // vector from `from` to `to` (periodic image included), m
};
struct HalfEdges {
  // Sized once to a bound and filled through a cursor; left uninitialised (a vector would
  // zero megabytes that add() overwrites).
  std::unique_ptr<HalfEdge[]> e;
  std::size_t n = 0, capacity = 0;
  explicit HalfEdges(std::size_t bound) : e(new HalfEdge[bound]), capacity(bound) {}
  void add(std::int32_t u, std::int32_t v, double x, double y, std::int32_t k) {
    MESOGRAN_ASSERT(n + 2 <= capacity);
    e[n++] = {-1, u, k, v, x, y};
    e[n++] = {-1, v, k, u, -x, -y};
  }
};

struct UnionFind {
  std::vector<std::int32_t> parent;
  explicit UnionFind(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  std::int32_t find(std::int32_t a) {
    while (parent[static_cast<std::size_t>(a)] != a)
      a = parent[static_cast<std::size_t>(a)] =
          parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(a)])];
    return a;
  }
  void unite(std::int32_t a, std::int32_t b) { // the smaller root joins: trees stay shallow
    a = find(a), b = find(b);
    if (a != b) parent[static_cast<std::size_t>(std::max(a, b))] = std::min(a, b);
  }
};

// One record per node: the walk reads all of it for each vertex.
struct Node {
  double x, y;         // position, m
  std::int64_t id;     // grain id, or -1 for wall nodes
  std::int32_t index;  // grain index, -1 for wall nodes
  std::int32_t wall;   // wall index of a wall node (corners: the first wall), else -1
  std::int32_t wall2;  // second wall of a corner, else -1
  std::int32_t anchor; // grain of a wall point's contact, else -1
};

// A node's outgoing half-edge and the pseudo-angle its ring is sorted by.
struct Out {
  double angle;   // increasing with atan2(dy, dx) over (-pi, pi]: sorting needs only the order
  std::int32_t h; // half-edge
};

// The planar graph of one state. Half-edges by their first node in CSR form:
// out_edges[first[v] .. first[v + 1]); after sort_rings, ring v is the live ones,
// out_edges[first[v] .. first[v] + live[v]), counterclockwise.
struct Graph {
  std::vector<Node> node;
  HalfEdges he;
  std::vector<std::int32_t> first;
  Buffer<Out> out_edges;
  std::vector<char> alive_edge, alive_node;
  std::vector<std::int32_t> live;
  Graph(std::size_t node_bound, std::size_t half_edge_bound) : he(half_edge_bound) {
    node.reserve(node_bound);
  }
  std::int32_t add_wall_node(std::int32_t w, std::int32_t w2, double x, double y,
                             std::int32_t anchor) {
    node.push_back({x, y, -1, -1, w, w2, anchor});
    return static_cast<std::int32_t>(node.size() - 1);
  }
};

void count_rattler(LoopSet& out, std::int64_t id, std::int32_t index) {
  ++out.rattlers;
  out.rattler_ids.push_back(id);
  out.rattler_index.push_back(index);
}

// Step 1: grains with fewer than two contacts are pruned until none is left (chains go too);
// returns which grains are kept.
std::vector<char> prune_rattlers(const dem::Grains& g, const dem::ContactList& c, LoopSet& out) {
  const std::size_t n = g.size();
  std::vector<int> degree(n, 0);
  std::vector<char> kept(n, 1);
  // Contact partners of each grain in CSR form (no allocation per grain).
  std::vector<std::uint32_t> nbr_first(n + 1, 0), nbr;
  for (std::size_t k = 0; k < c.size(); ++k) {
    if (c.fn[k] <= 0 || c.j[k] < 0) continue;
    ++nbr_first[c.i[k] + 1];
    ++nbr_first[static_cast<std::size_t>(c.j[k]) + 1];
  }
  std::partial_sum(nbr_first.begin(), nbr_first.end(), nbr_first.begin());
  nbr.resize(nbr_first[n]);
  {
    std::vector<std::uint32_t> fill(nbr_first.begin(), nbr_first.end() - 1);
    for (std::size_t k = 0; k < c.size(); ++k) {
      if (c.fn[k] <= 0) continue;
      ++degree[c.i[k]];
      if (c.j[k] < 0) continue; // walls count in the degree, never pruned
      const auto j = static_cast<std::uint32_t>(c.j[k]);
      ++degree[j];
      nbr[fill[c.i[k]]++] = j;
      nbr[fill[j]++] = c.i[k];
    }
  }
  std::vector<std::uint32_t> stack;
  for (std::size_t i = 0; i < n; ++i)
    if (degree[i] < 2) stack.push_back(static_cast<std::uint32_t>(i));
  while (!stack.empty()) {
    const std::uint32_t i = stack.back();
    stack.pop_back();
    if (!kept[i]) continue;
    kept[i] = 0;
    count_rattler(out, g.id[i], static_cast<std::int32_t>(i));
    for (std::uint32_t q = nbr_first[i]; q < nbr_first[i + 1]; ++q)
      if (const std::uint32_t j = nbr[q]; kept[j] && --degree[j] == 1) stack.push_back(j);
  }
  return kept;
}

// Step 2a: kept grains become nodes, their contacts edges; returns each grain's node (-1 if
// pruned).
std::vector<std::int32_t> add_grains(Graph& G, const dem::Grains& g, const dem::ContactList& c,
                                     const std::vector<char>& kept) {
  const std::size_t n = g.size();
  std::vector<std::int32_t> node_of(n, -1);
  for (std::size_t i = 0; i < n; ++i)
    if (kept[i]) {
      node_of[i] = static_cast<std::int32_t>(G.node.size());
      G.node.push_back({g.x[i], g.y[i], g.id[i], static_cast<std::int32_t>(i), -1, -1, -1});
    }
  for (std::size_t k = 0; k < c.size(); ++k) // grain-grain edges
    if (c.fn[k] > 0 && c.j[k] >= 0 && kept[c.i[k]] && kept[static_cast<std::size_t>(c.j[k])]) {
      const double l = c.ai[k] + c.aj[k];
      G.he.add(node_of[c.i[k]], node_of[static_cast<std::size_t>(c.j[k])], l * c.nx[k], l * c.ny[k],
               static_cast<std::int32_t>(k));
    }
  return node_of;
}

// Step 2b: wall chains: the contact points along each wall, sorted, ended by corners where the
// perpendicular wall also carries contacts; periodic walls close on themselves.
void add_wall_chains(Graph& G, const dem::Simulation& sim, const dem::ContactList& c,
                     const std::vector<char>& kept, const std::vector<std::int32_t>& node_of) {
  const dem::Grains& g = sim.grains;
  const std::size_t nw = sim.walls.size();
  struct Point {
    double t;          // coordinate along the wall
    std::int32_t node; // wall node
  };
  std::vector<std::vector<Point>> along(nw);
  std::vector<char> touched(nw, 0);
  for (std::size_t k = 0; k < c.size(); ++k) {
    if (c.fn[k] <= 0 || c.j[k] >= 0 || !kept[c.i[k]]) continue;
    const auto w = static_cast<std::int32_t>(-1 - c.j[k]);
    const dem::Wall& wall = sim.walls[static_cast<std::size_t>(w)];
    const std::uint32_t i = c.i[k];
    const double xi[2] = {g.x[i], g.y[i]};
    double d[2] = {0, 0};
    d[wall.axis] = wall.position - xi[wall.axis];
    const std::int32_t v =
        G.add_wall_node(w, -1, xi[0] + d[0], xi[1] + d[1], static_cast<std::int32_t>(i));
    G.he.add(node_of[i], v, d[0], d[1], static_cast<std::int32_t>(k));
    along[static_cast<std::size_t>(w)].push_back({xi[1 - wall.axis], v});
    touched[static_cast<std::size_t>(w)] = 1;
  }
  const bool periodic_x = sim.cell.periodic_x, periodic_y = sim.cell.periodic_y;
  for (std::size_t w = 0; w < nw; ++w) {
    if (!touched[w]) continue;
    const dem::Wall& wall = sim.walls[w];
    const int other = 1 - wall.axis; // the coordinate along the wall
    const bool periodic = other == 0 ? periodic_x : periodic_y;
    const double period = periodic ? sim.cell.width(other) : 0.0;
    auto& pts = along[w];
    if (periodic) {
      const double o = other == 0 ? sim.cell.origin.x() : sim.cell.origin.y();
      for (auto& p : pts)
        p.t = o + std::fmod(std::fmod(p.t - o, period) + period, period);
    }
    // Corners with touched perpendicular walls, at the ends of the chain.
    double lo_pos = 0, hi_pos = 0;
    std::int32_t lo_wall = -1, hi_wall = -1;
    if (!periodic)
      for (std::size_t u = 0; u < nw; ++u) {
        const dem::Wall& p = sim.walls[u];
        if (p.axis != other || !touched[u]) continue;
        if (p.side > 0)
          lo_wall = static_cast<std::int32_t>(u), lo_pos = p.position;
        else
          hi_wall = static_cast<std::int32_t>(u), hi_pos = p.position;
      }
    std::sort(pts.begin(), pts.end(), [](const Point& a, const Point& b) { return a.t < b.t; });
    std::vector<Point> chain;
    // Corners are marked -2 - (perpendicular wall) here and made nodes below, once per pair.
    if (lo_wall >= 0) chain.push_back({lo_pos, -2 - lo_wall});
    chain.insert(chain.end(), pts.begin(), pts.end());
    if (hi_wall >= 0) chain.push_back({hi_pos, -2 - hi_wall});
    pts.swap(chain);
  }
  // Corner nodes: one per pair of touched perpendicular walls, keyed by the two indices.
  std::vector<std::int32_t> corner_node(nw * nw, -1);
  auto corner_of = [&](std::int32_t a, std::int32_t b) {
    const auto lo = std::min(a, b), hi = std::max(a, b);
    auto& slot = corner_node[static_cast<std::size_t>(lo) * nw + static_cast<std::size_t>(hi)];
    if (slot < 0) {
      const dem::Wall &wa = sim.walls[static_cast<std::size_t>(lo)],
                      &wb = sim.walls[static_cast<std::size_t>(hi)];
      const double x = wa.axis == 0 ? wa.position : wb.position;
      const double y = wa.axis == 1 ? wa.position : wb.position;
      slot = G.add_wall_node(lo, hi, x, y, -1);
    }
    return slot;
  };
  for (std::size_t w = 0; w < nw; ++w) {
    if (!touched[w]) continue;
    const dem::Wall& wall = sim.walls[w];
    const int other = 1 - wall.axis;
    const bool periodic = other == 0 ? periodic_x : periodic_y;
    auto& pts = along[w];
    for (auto& p : pts)
      if (p.node <= -2) p.node = corner_of(static_cast<std::int32_t>(w), -2 - p.node);
    for (std::size_t k = 0; k + 1 < pts.size(); ++k) {
      double d[2] = {0, 0};
      d[other] = pts[k + 1].t - pts[k].t;
      G.he.add(pts[k].node, pts[k + 1].node, d[0], d[1], -1);
    }
    if (periodic && pts.size() > 1) {
      double d[2] = {0, 0};
      d[other] = pts.front().t + sim.cell.width(other) - pts.back().t;
      G.he.add(pts.back().node, pts.front().node, d[0], d[1], -1);
    }
  }
}

// Step 3: the half-edges by node (CSR) with their angles; then wall chain ends that lead
// nowhere (a wall touched on one side only) are pruned like rattlers, so that the open side of
// the packing stays the outer face.
void prune_open_ends(Graph& G, LoopSet& out) {
  const std::size_t nn = G.node.size(), nh = G.he.n;
  const HalfEdge* he = G.he.e.get();
  G.alive_edge.assign(nh, 1);
  G.alive_node.assign(nn, 1);
  G.first.assign(nn + 1, 0);
  G.out_edges.resize(nh);
  auto& first = G.first;
  for (std::size_t h = 0; h < nh; ++h)
    ++first[static_cast<std::size_t>(he[h].from) + 1];
  std::vector<int> deg(nn);
  for (std::size_t v = 0; v < nn; ++v)
    deg[v] = first[v + 1];
  std::partial_sum(first.begin(), first.end(), first.begin());
  {
    auto pseudo = [](double x, double y, double q) {
      return x >= 0 ? q : (y >= 0 ? 2.0 - q : -2.0 - q);
    };
    std::vector<std::int32_t> fill(first.begin(), first.end() - 1);
    for (std::size_t h = 0; h < nh; h += 2) { // a twin points the other way: one division
      const HalfEdge &e = he[h], &t = he[h + 1];
      const double q = e.dy / (std::fabs(e.dx) + std::fabs(e.dy));
      G.out_edges[static_cast<std::size_t>(fill[static_cast<std::size_t>(e.from)]++)] = {
          pseudo(e.dx, e.dy, q), static_cast<std::int32_t>(h)};
      G.out_edges[static_cast<std::size_t>(fill[static_cast<std::size_t>(t.from)]++)] = {
          pseudo(t.dx, t.dy, -q), static_cast<std::int32_t>(h + 1)};
    }
  }
  std::vector<std::int32_t> todo;
  for (std::size_t v = 0; v < nn; ++v)
    if (deg[v] < 2) todo.push_back(static_cast<std::int32_t>(v));
  while (!todo.empty()) {
    const auto v = static_cast<std::size_t>(todo.back());
    todo.pop_back();
    if (!G.alive_node[v]) continue;
    G.alive_node[v] = 0;
    if (G.node[v].id >= 0) count_rattler(out, G.node[v].id, G.node[v].index);
    for (std::int32_t q = first[v]; q < first[v + 1]; ++q) {
      const std::int32_t h = G.out_edges[static_cast<std::size_t>(q)].h;
      if (!G.alive_edge[static_cast<std::size_t>(h)]) continue;
      G.alive_edge[static_cast<std::size_t>(h)] = 0;
      G.alive_edge[static_cast<std::size_t>(h ^ 1)] = 0;
      const auto u = static_cast<std::size_t>(he[static_cast<std::size_t>(h)].to);
      if (G.alive_node[u] && --deg[u] == 1) todo.push_back(static_cast<std::int32_t>(u));
    }
  }
}

// Step 4: each node's live half-edges sorted counterclockwise, in place; the graph's nodes,
// edges and connected components counted.
void sort_rings(Graph& G, LoopSet& out) {
  const std::size_t nn = G.node.size(), nh = G.he.n;
  G.live.assign(nn, 0);
  for (std::size_t v = 0; v < nn; ++v) {
    if (!G.alive_node[v]) continue;
    Out* ring = G.out_edges.data() + G.first[v];
    std::size_t m = 0;
    for (std::int32_t q = 0; q < G.first[v + 1] - G.first[v]; ++q)
      if (G.alive_edge[static_cast<std::size_t>(ring[q].h)]) ring[m++] = ring[q];
    for (std::size_t a = 1; a < m; ++a) { // a handful of edges: insertion sort
      const Out x = ring[a];
      std::size_t b = a;
      for (; b > 0 && x.angle < ring[b - 1].angle; --b)
        ring[b] = ring[b - 1];
      ring[b] = x;
    }
    G.live[v] = static_cast<std::int32_t>(m);
  }
  UnionFind uf(nn);
  for (std::size_t h = 0; h < nh; h += 2) // half-edges come in twin pairs (h, h + 1)
    if (G.alive_edge[h]) uf.unite(G.he.e[h].from, G.he.e[h].to);
  for (std::size_t v = 0; v < nn; ++v)
    if (G.alive_node[v]) {
      ++out.nodes;
      if (uf.find(static_cast<std::int32_t>(v)) == static_cast<std::int32_t>(v)) ++out.components;
    }
  for (std::size_t h = 0; h < nh; ++h)
    if (G.alive_edge[h]) ++out.edges;
  out.edges /= 2;
}

// Step 5: faces. From (u -> v) go on to the neighbour of v just clockwise of u, the smallest
// left turn (Fig. 2.8a). Counterclockwise faces of positive area that close in the plane
// are loops; the outer face runs clockwise, faces around a periodic axis do not close.
// The walk follows next through memory it reads once: one record per half-edge.
void walk_faces(Graph& G, LoopSet& out) {
  const std::size_t nn = G.node.size(), nh = G.he.n;
  const std::vector<Node>& node = G.node;
  HalfEdge* step = G.he.e.get();
  for (std::size_t v = 0; v < nn; ++v) {
    const Out* around = G.out_edges.data() + G.first[v];
    const std::int32_t m = G.live[v];
    for (std::int32_t k = 0; k < m; ++k) // in along around[k]'s twin, out along around[k-1]
      step[static_cast<std::size_t>(around[k].h ^ 1)].next = around[k == 0 ? m - 1 : k - 1].h;
  }
  // Every live half-edge is one vertex of one face: nh bounds the output, which is written
  // through a cursor and trimmed at the end (no reallocation in the walk).
  for (auto* v : {&out.vgrain, &out.vwall, &out.vwall2, &out.vanchor, &out.vedge})
    v->resize(nh);
  out.vx.resize(nh);
  out.vy.resize(nh);
  out.vertex_first.reserve(nh / 3 + 2);
  out.loops.reserve(nh / 3 + 1);
  std::size_t nv = 0;
  std::vector<std::int32_t> run;
  out.member_first.reserve(nh / 3 + 2);
  out.member_id.reserve(nh);
  for (std::size_t h0 = 0; h0 < nh; ++h0) {
    if (!G.alive_edge[h0] || step[h0].next < 0) continue;
    // Positions relative to the first vertex; the node of each vertex waits in vgrain.
    const std::size_t base = nv;
    double px = 0, py = 0, area2 = 0;
    auto h = h0;
    do { // faces are cycles: the walk ends back at h0, already marked
      HalfEdge& e = step[h];
      out.vgrain[nv] = e.from;
      out.vedge[nv] = e.contact;
      out.vx[nv] = px;
      out.vy[nv] = py;
      ++nv;
      const double qx = px + e.dx, qy = py + e.dy;
      area2 += px * qy - py * qx;
      px = qx, py = qy;
      h = static_cast<std::size_t>(e.next);
      e.next = -1;
    } while (step[h].next >= 0);
    const double scale = std::fabs(px) + std::fabs(py);
    if (scale > 1e-9 * (std::sqrt(std::fabs(area2)) + 1e-300) || area2 <= 0) {
      nv = base; // not a loop: the outer face, or a face around a periodic axis
      continue;
    }
    const std::size_t nk = nv - base;
    std::int32_t* walk = out.vgrain.data() + base; // nodes, replaced by grain indices below
    GrainLoop L;
    L.area = 0.5 * area2;
    const std::size_t m0 = out.member_id.size();
    const Node& first_node = node[static_cast<std::size_t>(walk[0])];
    const double x0 = first_node.x, y0 = first_node.y;
    // Members: grains, and each maximal run of wall nodes counts its distinct walls.
    std::size_t start = 0; // start the count at a grain so that no wall run is split
    while (start < nk && node[static_cast<std::size_t>(walk[start])].id < 0)
      ++start;
    auto close_run = [&] {
      if (run.empty()) return;
      std::sort(run.begin(), run.end());
      L.walls += static_cast<int>(std::unique(run.begin(), run.end()) - run.begin());
      run.clear();
    };
    // The identity: a sum of the members' hashes does not depend on the walk's start or
    // direction (a set hash), plus the walls. One read of each node fills the vertex too.
    std::uint64_t key = 0;
    for (std::size_t k = 0, w = start; k < nk; ++k, w = w + 1 == nk ? 0 : w + 1) {
      const Node& nd = node[static_cast<std::size_t>(walk[w])];
      const std::size_t q = base + w;
      out.vx[q] += x0;
      out.vy[q] += y0;
      out.vgrain[q] = nd.index;
      out.vwall[q] = nd.wall;
      out.vwall2[q] = nd.wall2;
      out.vanchor[q] = nd.anchor;
      if (nd.id >= 0) {
        close_run();
        out.member_id.push_back(nd.id);
        key += identity_hash(static_cast<std::uint64_t>(nd.id));
      } else {
        run.push_back(nd.wall);
        if (nd.wall2 >= 0) run.push_back(nd.wall2);
      }
    }
    close_run();
    const std::size_t m1 = out.member_id.size();
    L.order = static_cast<int>(m1 - m0) + L.walls;
    L.key = identity_hash(static_cast<std::uint64_t>(L.walls) + 0x51ed2701ull) + key;
    out.member_first.push_back(static_cast<std::uint32_t>(m1));
    out.vertex_first.push_back(static_cast<std::uint32_t>(nv));
    out.enclosed_area += L.area;
    ++out.count[std::clamp(L.order, 3, 6) - 3];
    out.loops.push_back(std::move(L));
  }
  for (auto* v : {&out.vgrain, &out.vwall, &out.vwall2, &out.vanchor, &out.vedge})
    v->resize(nv);
  out.vx.resize(nv);
  out.vy.resize(nv);
}

} // namespace

std::uint64_t identity_hash(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

LoopSet find_loops(const dem::Simulation& sim, const dem::ContactList& c) {
  LoopSet out;
  const std::vector<char> kept = prune_rattlers(sim.grains, c, out);
  // Nodes: kept grains, then wall points (one per grain-wall contact) and box corners.
  // Half-edges: two per grain-grain contact, two per wall contact and two per wall-chain
  // segment (at most one per wall contact, plus the corners and periodic closures).
  const std::size_t nw = sim.walls.size();
  Graph G(sim.grains.size() + c.size() + 8, 4 * c.size() + 4 * nw + 8);
  const std::vector<std::int32_t> node_of = add_grains(G, sim.grains, c, kept);
  add_wall_chains(G, sim, c, kept, node_of);
  prune_open_ends(G, out);
  sort_rings(G, out);
  walk_faces(G, out);
  return out;
}

} // namespace mesogran::analysis
