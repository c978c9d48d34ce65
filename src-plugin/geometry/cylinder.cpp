#include "geometry/cylinder.h"

#include <cmath>

namespace pericrack {

namespace {
double get(const Vec3 &v, int k) { return k == 0 ? v.x : (k == 1 ? v.y : v.z); }
void set(Vec3 &v, int k, double s) { (k == 0 ? v.x : (k == 1 ? v.y : v.z)) = s; }
}    // namespace

Vec3 Cylinder::lo() const
{
  Vec3 e(r, r, r);
  set(e, axis, h);
  return c - e;
}

Vec3 Cylinder::hi() const
{
  Vec3 e(r, r, r);
  set(e, axis, h);
  return c + e;
}

std::string make_cylinder(int axis, const Vec3 &c, double radius, double length, Cylinder &out)
{
  if (axis < 0 || axis > 2) return "axis must be x, y or z";
  if (!finite(c) || !std::isfinite(radius) || !std::isfinite(length)) return "non-finite value";
  if (!(radius > 0.0)) return "radius must be positive";
  if (!(length > 0.0)) return "length must be positive";
  out.axis = axis;
  out.c = c;
  out.r = radius;
  out.h = 0.5 * length;
  return "";
}

bool inside(const Cylinder &cyl, const Vec3 &p)
{
  // same arithmetic as nearest_surface_rel, so inside() and depth > 0 never disagree
  return nearest_surface_rel(cyl, p - cyl.c).depth > 0.0;
}

SurfaceHit nearest_surface_rel(const Cylinder &cyl, const Vec3 &d)
{
  const int a = cyl.axis, b = (a + 1) % 3, e = (a + 2) % 3;
  const double t = get(d, a), db = get(d, b), de = get(d, e);
  const double rho = std::sqrt(db * db + de * de);
  const double to_face = cyl.h - std::fabs(t), to_side = cyl.r - rho;
  const bool in = to_face > 0.0 && to_side > 0.0;
  SurfaceHit s;
  // ties go to the face: the usual case of a body pressed by the flat end
  if (to_face <= to_side) {
    const double sg = t >= 0.0 ? 1.0 : -1.0;
    s.point = d;
    set(s.point, a, sg * cyl.h);
    set(s.normal, a, sg);
    s.depth = in ? to_face : 0.0;
    s.face = true;
  } else {
    // on the axis every radial direction is nearest: take the first transverse axis
    const double ub = rho > 0.0 ? db / rho : 1.0, ue = rho > 0.0 ? de / rho : 0.0;
    s.point = d;
    set(s.point, b, cyl.r * ub);
    set(s.point, e, cyl.r * ue);
    set(s.normal, b, ub);
    set(s.normal, e, ue);
    s.depth = in ? to_side : 0.0;
  }
  s.point = s.point + cyl.c;
  return s;
}

SurfaceHit nearest_surface(const Cylinder &cyl, const Vec3 &p) { return nearest_surface_rel(cyl, p - cyl.c); }

double penetration(const Cylinder &cyl, const Vec3 &p)
{
  return inside(cyl, p) ? nearest_surface(cyl, p).depth : 0.0;
}

bool box_near(const Cylinder &cyl, const Vec3 &lo, const Vec3 &hi, double margin)
{
  const Vec3 a = cyl.lo(), b = cyl.hi();
  for (int k = 0; k < 3; k++)
    if (get(lo, k) > get(b, k) + margin || get(hi, k) < get(a, k) - margin) return false;
  return true;
}

}    // namespace pericrack
