// Crack path over a lattice point set: nodes keyed by lattice cell, links within `link`,
// Dijkstra from the root, branches by their distance from the branches already found.
#include "geometry/crack_path.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <queue>
#include <unordered_map>
#include <utility>

namespace pericrack {

namespace {

const double INF = std::numeric_limits<double>::infinity();
const int64_t OFF = int64_t(1) << 20;    // cell indices are offset into [0, 2^21) per axis

uint64_t pack(const int64_t c[3])
{
  return (static_cast<uint64_t>(c[0] + OFF) << 42) | (static_cast<uint64_t>(c[1] + OFF) << 21) |
      static_cast<uint64_t>(c[2] + OFF);
}

struct Graph {
  std::vector<Vec3> node;
  std::vector<std::vector<std::pair<int, double>>> adj;
};

// Multi-source Dijkstra: distance to the nearest source and the predecessor towards it. Ties are
// settled by node index, so the answer depends only on the order of the nodes.
void dijkstra(const Graph &g, const std::vector<int> &sources, std::vector<double> &dist,
              std::vector<int> &parent)
{
  const int n = static_cast<int>(g.node.size());
  dist.assign(n, INF);
  parent.assign(n, -1);
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> q;
  for (int s : sources) {
    dist[s] = 0.0;
    q.push({0.0, s});
  }
  while (!q.empty()) {
    const Item it = q.top();
    q.pop();
    if (it.first > dist[it.second]) continue;
    for (const auto &e : g.adj[it.second]) {
      const double d = it.first + e.second;
      if (d < dist[e.first] || (d == dist[e.first] && parent[e.first] > it.second)) {
        const bool better = d < dist[e.first];
        dist[e.first] = d;
        parent[e.first] = it.second;
        if (better) q.push({d, e.first});
      }
    }
  }
}

}    // namespace

PathResult crack_path(const std::vector<Vec3> &points, const SeedLine &seed, const PathOptions &opt)
{
  PathResult r;
  r.tip = r.root = seed.a;
  const double h = opt.spacing;
  if (points.empty() || !(h > 0.0) || !(opt.link >= h)) return r;

  // 1. nodes: lattice cells, or in-plane columns holding enough cracked points
  Graph g;
  std::vector<int> count;
  std::vector<std::array<int64_t, 3>> cells;
  std::unordered_map<uint64_t, int> index;
  // cells are counted from a lattice site (the first point), not from the seed: a seed half a
  // spacing off the lattice (mid-slot, on a face) puts every point within round-off of a cell
  // boundary, so neighbouring columns could share a cell and the links between them be lost
  const Vec3 origin = points.front();
  // the lattice cell of a point (along the thickness axis: 0); false outside the keys' range
  auto cell_of = [&](const Vec3 &p, int64_t c[3]) {
    for (int k = 0; k < 3; k++) c[k] = static_cast<int64_t>(std::llround((p[k] - origin[k]) / h));
    if (opt.axis >= 0) c[opt.axis] = 0;
    return std::abs(c[0]) < OFF && std::abs(c[1]) < OFF && std::abs(c[2]) < OFF;
  };
  for (const Vec3 &p : points) {
    int64_t c[3];
    if (!cell_of(p, c)) continue;
    const auto ins = index.emplace(pack(c), static_cast<int>(g.node.size()));
    if (ins.second) {
      Vec3 q = p;
      if (opt.axis == 0) q.x = seed.a.x;
      if (opt.axis == 1) q.y = seed.a.y;
      if (opt.axis == 2) q.z = seed.a.z;
      g.node.push_back(q);
      count.push_back(1);
      cells.push_back({c[0], c[1], c[2]});
    } else {
      count[ins.first->second]++;
    }
  }
  // node order by lattice cell, so nothing below depends on the order of the input points; a
  // node is `eligible` (may be the root, the tip or a branch's end) when cracked through enough
  // of the thickness; the path may pass through the other nodes (a front not yet through)
  std::vector<char> eligible;
  {
    std::vector<int> ord(g.node.size());
    for (size_t i = 0; i < ord.size(); i++) ord[i] = static_cast<int>(i);
    std::sort(ord.begin(), ord.end(), [&](int a, int b) { return cells[a] < cells[b]; });
    Graph sorted;
    std::vector<std::array<int64_t, 3>> scells;
    index.clear();
    for (int i : ord) {
      index.emplace(pack(cells[i].data()), static_cast<int>(sorted.node.size()));
      sorted.node.push_back(g.node[i]);
      scells.push_back(cells[i]);
      eligible.push_back(opt.axis < 0 || count[i] >= opt.through);
    }
    g = sorted;
    cells = scells;
  }
  const int n = static_cast<int>(g.node.size());
  if (n == 0) return r;

  // 2. links between nodes within `link`, found through the cell keys
  g.adj.assign(n, {});
  const int64_t reach = static_cast<int64_t>(std::ceil(opt.link / h));
  const double link2 = opt.link * opt.link;
  for (int i = 0; i < n; i++) {
    int64_t c[3];
    for (int64_t a = -reach; a <= reach; a++)
      for (int64_t b = -reach; b <= reach; b++)
        for (int64_t e = -reach; e <= reach; e++) {
          if (opt.axis == 0 && a) continue;
          if (opt.axis == 1 && b) continue;
          if (opt.axis == 2 && e) continue;
          c[0] = cells[i][0] + a, c[1] = cells[i][1] + b, c[2] = cells[i][2] + e;
          const auto it = index.find(pack(c));
          if (it == index.end() || it->second == i) continue;
          const Vec3 d = g.node[it->second] - g.node[i];
          if (dot(d, d) <= link2) g.adj[i].push_back({it->second, norm(d)});
        }
  }

  // 3. the root. The nodes within capture + link of the seed are the candidates; they may lie in
  //    several components (a small damage zone at the notch corner beside the macro-crack). The
  //    crack is the candidates' component whose through node reaches farthest from the seed (or
  //    along `direction`); its root is its candidate nearest the seed, through or not (a crack
  //    that starts in a few layers at the seed and is through only further on is rooted at the
  //    seed). Without a through node in any of them: the nearest candidate, length 0.
  // how far a node reaches: along `direction`, else its distance from the seed (root and tip alike)
  auto reach_of = [&](int i) {
    return opt.dir ? dot(g.node[i] - seed.a, *opt.dir) : seed.distance(g.node[i], opt.axis);
  };
  std::vector<int> comp(n, -1);
  int root = -1;
  {
    int ncomp = 0;
    std::vector<int> stack;
    for (int s0 = 0; s0 < n; s0++) {
      if (comp[s0] >= 0) continue;
      comp[s0] = ncomp;
      stack.assign(1, s0);
      while (!stack.empty()) {
        const int v = stack.back();
        stack.pop_back();
        for (const auto &e : g.adj[v])
          if (comp[e.first] < 0) comp[e.first] = ncomp, stack.push_back(e.first);
      }
      ncomp++;
    }
    std::vector<double> comp_reach(ncomp, -INF);    // farthest through node per component
    for (int i = 0; i < n; i++)
      if (eligible[i]) comp_reach[comp[i]] = std::max(comp_reach[comp[i]], reach_of(i));
    // (a seed segment: of equally near candidates, the one nearest its point a; a point seed
    // has along = 0 for all, and the lower index wins)
    double best = INF, rbest = -INF, sbest = INF;
    for (int i = 0; i < n; i++) {
      const double d = seed.distance(g.node[i], opt.axis);
      if (d > opt.capture + opt.link) continue;
      const double rc = comp_reach[comp[i]];
      const double s = seed.along(g.node[i], opt.axis);
      if (rc > rbest || (rc == rbest && (d < best || (d == best && s < sbest))))
        rbest = rc, best = d, sbest = s, root = i;
    }
  }
  if (root < 0) return r;
  r.found = true;
  r.root = g.node[root];
  r.root_along = seed.along(r.root, opt.axis);
  if (opt.previous_root) {
    // damage never heals: the earlier root is still a node, in this component unless the crack
    // tracked now is another one
    int64_t c[3];
    const auto it = cell_of(*opt.previous_root, c) ? index.find(pack(c)) : index.end();
    r.same_crack = it != index.end() && comp[it->second] == comp[root];
  }

  // 4. the component of the root and its tip
  std::vector<double> dist;
  std::vector<int> parent;
  dijkstra(g, {root}, dist, parent);
  int tip = root;
  double tbest = -INF;
  for (int i = 0; i < n; i++) {
    if (dist[i] == INF) continue;
    r.nodes++;
    if (!eligible[i]) continue;
    const double m = reach_of(i);
    if (m > tbest) tbest = m, tip = i;
  }
  r.tip = g.node[tip];

  // 5. the main branch, resampled: chords between nodes `resample` apart along the graph
  std::vector<int> path;
  for (int v = tip; v != -1; v = parent[v]) path.push_back(v);
  std::reverse(path.begin(), path.end());
  r.polyline.push_back(g.node[root]);
  r.arc.push_back(0.0);
  double last = 0.0;
  for (size_t k = 1; k < path.size(); k++) {
    const int v = path[k];
    if (dist[v] - last >= opt.resample || k + 1 == path.size()) {
      r.arc.push_back(r.arc.back() + norm(g.node[v] - r.polyline.back()));
      r.polyline.push_back(g.node[v]);
      last = dist[v];
    }
  }
  r.length = r.arc.back();

  // 6. branches: the node farthest (along the graph) from the branches found so far starts a new
  //    one when it is at least branch_min away; its way back is the branch, where it meets them a
  //    branch point. Bounded: at most 1 + nodes / branch_min-long branches, and 64.
  r.branches = r.length >= opt.branch_min ? 1 : 0;
  if (!(opt.branch_min > 0.0) || path.size() < 2) return r;
  std::vector<int> found(path.begin(), path.end());
  std::vector<char> junction(n, 0);
  for (int iter = 0; iter < 64; iter++) {
    std::vector<double> dfrom;
    std::vector<int> back;
    dijkstra(g, found, dfrom, back);
    int far = -1;
    double fbest = -1.0;
    for (int i = 0; i < n; i++)
      if (eligible[i] && dist[i] != INF && dfrom[i] > fbest) fbest = dfrom[i], far = i;
    if (far < 0 || fbest < opt.branch_min) break;
    int v = far;
    while (back[v] != -1) {
      found.push_back(v);
      v = back[v];
    }
    if (!junction[v]) r.branch_points++;
    junction[v] = 1;
    r.branches++;
  }
  return r;
}

}    // namespace pericrack
