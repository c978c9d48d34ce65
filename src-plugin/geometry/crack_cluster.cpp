// Seed cluster by a breadth-first flood fill over a sorted cell grid.
#include "geometry/crack_cluster.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace pericrack {

namespace {

double d2(const Vec3 &a, const Vec3 &b)
{
  const Vec3 d = a - b;
  return dot(d, d);
}

// Pick the tip among the members; shared by both versions so they agree on the tie rule.
void choose_tip(const std::vector<Vec3> &pts, const SeedLine &seed, const Vec3 *dir, ClusterResult &r)
{
  std::sort(r.members.begin(), r.members.end());
  double best = -1e300;
  r.tip = -1;
  for (int i : r.members) {
    const double m = dir ? dot(pts[i] - seed.a, *dir) : seed.distance2(pts[i]);
    if (m > best) {    // strict: the lower index wins a tie
      best = m;
      r.tip = i;
    }
  }
}

const int BITS = 20;                      // per axis in the packed cell key
const int64_t MAXC = (int64_t(1) << BITS) - 1;

}    // namespace

ClusterResult seed_cluster(const std::vector<Vec3> &pts, const SeedLine &seed, double link,
                           double capture, const Vec3 *dir, const std::vector<char> *rootable,
                           int capture_axis)
{
  ClusterResult r;
  const int n = static_cast<int>(pts.size());
  if (n == 0 || !(link >= 0.0) || !(capture >= 0.0)) return r;

  Vec3 lo = pts[0], hi = pts[0];
  for (const Vec3 &p : pts) {
    lo = Vec3(std::min(lo.x, p.x), std::min(lo.y, p.y), std::min(lo.z, p.z));
    hi = Vec3(std::max(hi.x, p.x), std::max(hi.y, p.y), std::max(hi.z, p.z));
  }
  // cell edge >= link so that linked points lie in the same or an adjacent cell; grow it when the
  // box would need more cells per axis than the key holds
  double h = std::max(link, 1e-300);
  for (int k = 0; k < 3; k++) h = std::max(h, (hi[k] - lo[k]) / static_cast<double>(MAXC - 2));
  auto cell = [&](const Vec3 &p, int k) {
    return std::min<int64_t>(MAXC, std::max<int64_t>(0, static_cast<int64_t>(std::floor((p[k] - lo[k]) / h))));
  };
  auto key = [](int64_t cx, int64_t cy, int64_t cz) { return (cx << (2 * BITS)) | (cy << BITS) | cz; };

  // points sorted by cell key: a cell's points are one contiguous range found by binary search
  std::vector<std::pair<int64_t, int>> order(n);
  for (int i = 0; i < n; i++) order[i] = {key(cell(pts[i], 0), cell(pts[i], 1), cell(pts[i], 2)), i};
  std::sort(order.begin(), order.end());

  std::vector<char> seen(n, 0);
  std::vector<int> queue;
  const double link2 = link * link, cap2 = capture * capture;

  // roots: within capture of the seed (a brute scan: the seed may lie far outside the grid)
  for (int i = 0; i < n; i++)
    if (seed.distance2(pts[i], capture_axis) <= cap2 && (!rootable || (*rootable)[i])) {
      seen[i] = 1;
      queue.push_back(i);
    }

  for (size_t head = 0; head < queue.size(); head++) {
    const Vec3 &p = pts[queue[head]];
    const int64_t c[3] = {cell(p, 0), cell(p, 1), cell(p, 2)};
    for (int64_t ax = std::max<int64_t>(0, c[0] - 1); ax <= std::min(MAXC, c[0] + 1); ax++)
      for (int64_t ay = std::max<int64_t>(0, c[1] - 1); ay <= std::min(MAXC, c[1] + 1); ay++)
        for (int64_t az = std::max<int64_t>(0, c[2] - 1); az <= std::min(MAXC, c[2] + 1); az++) {
          const int64_t k = key(ax, ay, az);
          auto it = std::lower_bound(order.begin(), order.end(), std::make_pair(k, -1));
          for (; it != order.end() && it->first == k; ++it) {
            const int j = it->second;
            if (seen[j] || d2(pts[j], p) > link2) continue;
            seen[j] = 1;
            queue.push_back(j);
          }
        }
  }
  r.members = queue;
  choose_tip(pts, seed, dir, r);
  return r;
}

ClusterResult seed_cluster_brute(const std::vector<Vec3> &pts, const SeedLine &seed, double link,
                                 double capture, const Vec3 *dir, const std::vector<char> *rootable,
                                 int capture_axis)
{
  ClusterResult r;
  const int n = static_cast<int>(pts.size());
  std::vector<char> in(n, 0);
  for (int i = 0; i < n; i++) in[i] = seed.distance2(pts[i], capture_axis) <= capture * capture && (!rootable || (*rootable)[i]);
  // repeat full sweeps until nothing joins: the plain O(n^2)-per-sweep definition
  for (bool grew = true; grew;) {
    grew = false;
    for (int i = 0; i < n; i++) {
      if (in[i]) continue;
      for (int j = 0; j < n; j++)
        if (in[j] && d2(pts[i], pts[j]) <= link * link) {
          in[i] = 1;
          grew = true;
          break;
        }
    }
  }
  for (int i = 0; i < n; i++)
    if (in[i]) r.members.push_back(i);
  choose_tip(pts, seed, dir, r);
  return r;
}

}    // namespace pericrack
