// A crack as a finite rectangle in 3-D, and the exact test of whether a bond crosses it.
#ifndef PERICRACK_CRACK_RECT_H
#define PERICRACK_CRACK_RECT_H

#include "geometry/vec3.h"

#include <cmath>

#include <string>

namespace pericrack {

struct CrackRect {
  Vec3 c;          // centre
  Vec3 n, u, v;    // unit normal, unit in-plane axes, v = n x u
  double hu = 0.0, hv = 0.0;    // half lengths along u and v
  bool is_segment = false;      // made from a through-thickness xy segment
  // The numbers it was made from, so a written crack file rebuilds it bit for bit:
  // segment: x1 y1 x2 y2 zlo zhi; plane: cx cy cz nx ny nz ux uy uz lu lv.
  double args[11] = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0};
  const double *seg() const { return args; }    // x1 y1 x2 y2 zlo zhi of a segment

  Vec3 lo() const;    // axis-aligned bounding box
  Vec3 hi() const;
};

// Both return an empty string on success, otherwise what is wrong with the input.
// u is accepted when |n.u| <= 1e-6 |n||u| and is then made exactly perpendicular to n.
std::string make_plane(const Vec3 &c, const Vec3 &n, const Vec3 &u, double lu, double lv,
                       CrackRect &out);
std::string make_segment(double x1, double y1, double x2, double y2, double zlo, double zhi,
                         CrackRect &out);

// True when the bond p-q is cut by the crack. Side convention: a point with n.(x-c) >= 0 is on
// the + side, so the test is exact and symmetric on lattices with points on the plane: the bond is
// cut when its ends lie on different sides and the crossing point lies in the closed rectangle.
// A bond lying in the plane of the crack (both ends on the + side) is not cut.
// For a segment the extrusion test is zlo <= z <= zhi on the crossing point itself.
bool cuts(const CrackRect &crack, const Vec3 &p, const Vec3 &q);

// The two steps of cuts(), for callers that reuse one end's side over many bonds:
// signed distance n.(x-c) of a point (its side is: >= 0), and the rectangle test of a bond
// whose ends lie on different sides, given both signed distances.
inline double signed_distance(const CrackRect &k, const Vec3 &x) { return dot(k.n, x - k.c); }
inline bool crossing_inside(const CrackRect &k, const Vec3 &p, const Vec3 &q, double dp, double dq)
{
  const double t = dp / (dp - dq);    // dp != dq since their signs differ
  const Vec3 x = p + t * (q - p);
  const Vec3 r = x - k.c;
  if (std::fabs(dot(k.u, r)) > k.hu) return false;
  // a segment's extrusion is tested on z itself, so points exactly at zlo or zhi are inside
  if (k.is_segment) return x.z >= k.args[4] && x.z <= k.args[5];
  return std::fabs(dot(k.v, r)) <= k.hv;
}

// Distance from point x to the closed rectangle.
double distance(const CrackRect &crack, const Vec3 &x);

// True when the two (closed) rectangles share a point: used to refuse crossing micro-cracks.
bool rects_intersect(const CrackRect &a, const CrackRect &b);

// Distance between two segments in the xy plane (0 when they cross).
double segment_distance_2d(const double a[4], const double b[4]);

}    // namespace pericrack

#endif
