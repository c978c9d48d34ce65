// Connectivity of cracked particles: the cluster of a point set that is connected to a seed point
// through links no longer than a connection distance, and its member farthest from the seed.
// Pure code (no LAMMPS); compute crack/tip runs it on the gathered cracked particles.
#ifndef PERICRACK_CRACK_CLUSTER_H
#define PERICRACK_CRACK_CLUSTER_H

#include "geometry/seed_line.h"

#include <vector>

namespace pericrack {

struct ClusterResult {
  std::vector<int> members;    // indices into the point set, ascending
  int tip = -1;                // member farthest from the seed (or along the direction); -1: none
};

// Members: points within `capture` of the seed, and every point reachable from them through
// steps of length <= `link` between points. Tip: the member with the largest |p - seed| or, when
// `dir` is non-null, the largest (p - seed).dir, ties broken by the lower index so the answer
// depends only on the order of the input. Uses a uniform cell grid (cell edge >= link): expected
// cost O(n log n) for n points. When `rootable` is given, only points with rootable[i] != 0 can
// be captured by the seed (the others join only through links). When `capture_axis` is 0, 1 or 2,
// the capture distance leaves that coordinate out (measured in the plane normal to the axis: a
// crack that starts in a plate's surface layers next to a seed at mid-thickness is captured).
// A seed segment (SeedLine) captures the points within `capture` of the segment; the tip is then
// measured from the segment too (along `dir`: from its point a). A point seed is a plain point.
ClusterResult seed_cluster(const std::vector<Vec3> &points, const SeedLine &seed, double link,
                           double capture, const Vec3 *dir = nullptr,
                           const std::vector<char> *rootable = nullptr, int capture_axis = -1);

// The same answer by the O(n^2) definition; for tests.
ClusterResult seed_cluster_brute(const std::vector<Vec3> &points, const SeedLine &seed, double link,
                                 double capture, const Vec3 *dir = nullptr,
                                 const std::vector<char> *rootable = nullptr, int capture_axis = -1);

}    // namespace pericrack

#endif
