// Nearest point of a seed segment; a point seed (or a segment along the left-out axis) is its a.
#include "geometry/seed_line.h"

#include <algorithm>

namespace pericrack {

double SeedLine::param(const Vec3 &p, int axis) const
{
  const Vec3 d = drop_axis(b - a, axis);
  const double len2 = dot(d, d);
  if (!(len2 > 0.0)) return 0.0;
  return std::min(1.0, std::max(0.0, dot(drop_axis(p - a, axis), d) / len2));
}

Vec3 SeedLine::offset(const Vec3 &p, int axis) const
{
  const double t = param(p, axis);
  return drop_axis(t == 0.0 ? p - a : p - (a + t * (b - a)), axis);
}

double SeedLine::along(const Vec3 &p, int axis) const
{
  return param(p, axis) * norm(drop_axis(b - a, axis));
}

}    // namespace pericrack
