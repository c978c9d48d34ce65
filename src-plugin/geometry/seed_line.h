// The seed of a tracked crack: a point (e.g. a notch tip) or the segment from that point along a
// notch (its tip and both flanks, within the capture distance), so that a crack that starts
// anywhere on the notch is the notch's crack. Distances may leave out one axis (a plate's
// thickness). A point seed gives exactly the arithmetic of a plain point: p - a.
// Pure code (no LAMMPS).
#ifndef PERICRACK_SEED_LINE_H
#define PERICRACK_SEED_LINE_H

#include "geometry/vec3.h"

namespace pericrack {

struct SeedLine {
  Vec3 a, b;    // a: the seed point (the notch tip); b: the far end (a for a point seed)
  SeedLine() = default;
  SeedLine(const Vec3 &p) : a(p), b(p) {}    // NOLINT: a point is a seed line
  SeedLine(const Vec3 &a_, const Vec3 &b_) : a(a_), b(b_) {}

  // The parameter t in [0, 1] of the point a + t (b - a) nearest p, measured in the plane normal
  // to `axis` (0, 1, 2; -1: in 3-D). 0 when the segment has no length in that plane.
  double param(const Vec3 &p, int axis = -1) const;
  // p minus its nearest point of the segment, the component along `axis` left out (zero)
  Vec3 offset(const Vec3 &p, int axis = -1) const;
  double distance2(const Vec3 &p, int axis = -1) const
  {
    const Vec3 d = offset(p, axis);
    return dot(d, d);
  }
  double distance(const Vec3 &p, int axis = -1) const { return norm(offset(p, axis)); }
  // how far along the segment, from a, p's nearest point lies (in the plane normal to `axis`)
  double along(const Vec3 &p, int axis = -1) const;
};

// v with its component along axis (0, 1, 2) set to zero; v itself for axis -1
inline Vec3 drop_axis(Vec3 v, int axis)
{
  if (axis == 0) v.x = 0.0;
  if (axis == 1) v.y = 0.0;
  if (axis == 2) v.z = 0.0;
  return v;
}

}    // namespace pericrack

#endif
