// A solid, axis-aligned circular cylinder: inside test, nearest surface point, outward normal,
// penetration depth and bounding box. Pure math (no LAMMPS), used by fix peri/impactor.
#ifndef PERICRACK_CYLINDER_H
#define PERICRACK_CYLINDER_H

#include "geometry/vec3.h"

#include <string>

namespace pericrack {

struct Cylinder {
  int axis = 0;        // 0, 1, 2 = x, y, z
  Vec3 c;              // centre (middle of the axis segment)
  double r = 0.0;      // radius
  double h = 0.0;      // half length

  Vec3 lo() const;     // axis-aligned bounding box
  Vec3 hi() const;
};

// Empty string on success, otherwise what is wrong. length is the full length along the axis.
std::string make_cylinder(int axis, const Vec3 &c, double radius, double length, Cylinder &out);

// Where a point inside the cylinder leaves it by the shortest way.
struct SurfaceHit {
  Vec3 point;          // nearest point of the surface (flat faces and side alike)
  Vec3 normal;         // unit outward normal there
  double depth = 0.0;  // distance from the point to that surface point (0 when not inside)
  bool face = false;   // true when the nearest surface is a flat end face
};

// Strictly inside: points on the surface are not inside (they are in touch, not in contact).
bool inside(const Cylinder &cyl, const Vec3 &p);

// Nearest surface point of a point given relative to the centre (d = p - c, already
// minimum-imaged by the caller when the box is periodic). Meaningful for inside points; for
// outside points depth is 0 and point/normal are still the nearest point of the closer
// of the face planes or side cylinder (as for inside points).
SurfaceHit nearest_surface_rel(const Cylinder &cyl, const Vec3 &d);
SurfaceHit nearest_surface(const Cylinder &cyl, const Vec3 &p);

// Penetration depth: distance to the surface for inside points, 0 outside.
double penetration(const Cylinder &cyl, const Vec3 &p);

// True when the closed box [lo, hi] and the cylinder's bounding box grown by margin overlap.
bool box_near(const Cylinder &cyl, const Vec3 &lo, const Vec3 &hi, double margin);

}    // namespace pericrack

#endif
