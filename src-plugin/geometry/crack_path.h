// The path of a crack through its cracked particles: a skeleton graph over lattice points, the
// main branch from the root (next to the seed) to the tip followed along the graph, its arc length
// after resampling (so lattice zig-zag does not count as length), and its branches.
// Pure code (no LAMMPS); compute crack/tip runs it on the members of the seed cluster.
#ifndef PERICRACK_CRACK_PATH_H
#define PERICRACK_CRACK_PATH_H

#include "geometry/seed_line.h"

#include <vector>

namespace pericrack {

struct PathOptions {
  double spacing = 0.0;      // lattice spacing: points are keyed by their lattice cell
  double link = 0.0;         // two nodes closer than this are joined (>= spacing)
  double capture = 0.0;      // root candidates: the nodes within capture + link of the seed
  double resample = 0.0;     // arc length: chords between path nodes this far apart along the path
  double branch_min = 0.0;   // a side branch counts when it is at least this long
  const Vec3 *dir = nullptr; // tip: largest (p - seed).dir, else largest distance from the seed
                             // (in-plane; from the seed segment when the seed is one)
  // Through-thickness mode: axis (0, 1, 2) of the thickness, or -1 for plain 3-D points. A node is
  // then an in-plane column of the lattice holding cracked points; it sits at the seed's
  // coordinate along the axis. Only columns with at least `through` of them (out of the body's
  // layers) may be the tip or a branch's end. The root may be any node: among the candidates'
  // components the one whose through node reaches farthest is the crack, rooted at its candidate
  // nearest the seed, so a crack rooted at the seed in a few layers counts once it is through
  // further on, and a small damage zone beside the seed does not hide the macro-crack.
  int axis = -1;
  int through = 1;
  // the root of an earlier call, if any: the result says whether it is in this root's component
  // (the same crack) or not (the crack tracked now is another one)
  const Vec3 *previous_root = nullptr;
};

struct PathResult {
  std::vector<Vec3> polyline;   // the resampled main branch, root first, tip last
  std::vector<double> arc;      // arc length at each polyline point (arc.back() = length)
  Vec3 tip;                     // the tip node (seed when there is no path)
  Vec3 root;                    // the root node (seed when there is no path)
  double root_along = 0.0;      // how far along the seed segment, from its point a, the root lies
  bool same_crack = true;       // previous_root (given) is a node of the root's component
  bool found = false;           // a root was found
  double length = 0.0;          // arc length of the main branch
  int nodes = 0;                // nodes of the root's component
  int branches = 0;             // branches of length >= branch_min (a straight crack: 1)
  int branch_points = 0;        // nodes where a crack splits into two or more such branches
};

// `seed`: a point, or a segment (e.g. along a notch): the root candidates are the nodes within
// capture + link of the segment; among equally near ones the root is the one nearest its point a.
PathResult crack_path(const std::vector<Vec3> &points, const SeedLine &seed, const PathOptions &opt);

}    // namespace pericrack

#endif
