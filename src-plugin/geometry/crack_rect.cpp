#include "geometry/crack_rect.h"

#include <algorithm>
#include <cmath>

namespace pericrack {

Vec3 CrackRect::lo() const
{
  double e[3];
  for (int k = 0; k < 3; k++) e[k] = hu * std::fabs(u[k]) + hv * std::fabs(v[k]);
  return {c.x - e[0], c.y - e[1], c.z - e[2]};
}

Vec3 CrackRect::hi() const
{
  double e[3];
  for (int k = 0; k < 3; k++) e[k] = hu * std::fabs(u[k]) + hv * std::fabs(v[k]);
  return {c.x + e[0], c.y + e[1], c.z + e[2]};
}

std::string make_plane(const Vec3 &c, const Vec3 &n, const Vec3 &u, double lu, double lv,
                       CrackRect &out)
{
  if (!finite(c) || !finite(n) || !finite(u) || !std::isfinite(lu) || !std::isfinite(lv))
    return "non-finite value";
  if (lu <= 0.0 || lv <= 0.0) return "lengths must be positive";
  // scaled by powers of two: an axis like 0 1e200 0 is that of 0 1 0
  const Vec3 ns = pow2_scaled(n), us = pow2_scaled(u);
  const double nn = norm(ns), nu = norm(us);
  if (nn == 0.0) return "normal is the zero vector";
  if (nu == 0.0) return "in-plane axis u is the zero vector";
  if (std::fabs(dot(ns, us)) > 1.0e-6 * nn * nu) return "in-plane axis u is not perpendicular to the normal";
  out.c = c;
  out.n = (1.0 / nn) * ns;
  const Vec3 uu = us - dot(us, out.n) * out.n;
  out.u = (1.0 / norm(uu)) * uu;
  out.v = cross(out.n, out.u);
  out.hu = 0.5 * lu;
  out.hv = 0.5 * lv;
  out.is_segment = false;
  const double a[11] = {c.x, c.y, c.z, n.x, n.y, n.z, u.x, u.y, u.z, lu, lv};
  std::copy(a, a + 11, out.args);
  return "";
}

std::string make_segment(double x1, double y1, double x2, double y2, double zlo, double zhi,
                         CrackRect &out)
{
  if (!std::isfinite(x1) || !std::isfinite(y1) || !std::isfinite(x2) || !std::isfinite(y2) ||
      !std::isfinite(zlo) || !std::isfinite(zhi))
    return "non-finite value";
  const double len = std::hypot(x2 - x1, y2 - y1);
  if (!std::isfinite(len)) return "segment length overflows (its end points are too far apart)";
  if (len <= 0.0) return "segment has zero length";
  if (zhi <= zlo) return "zhi must be larger than zlo";
  const Vec3 u((x2 - x1) / len, (y2 - y1) / len, 0.0);
  const Vec3 n(-u.y, u.x, 0.0);
  std::string err = make_plane(Vec3(0.5 * (x1 + x2), 0.5 * (y1 + y2), 0.5 * (zlo + zhi)), n, u,
                               len, zhi - zlo, out);
  out.is_segment = true;
  const double s[11] = {x1, y1, x2, y2, zlo, zhi, 0, 0, 0, 0, 0};
  std::copy(s, s + 11, out.args);
  return err;
}

bool cuts(const CrackRect &k, const Vec3 &p, const Vec3 &q)
{
  const double dp = signed_distance(k, p), dq = signed_distance(k, q);
  if ((dp >= 0.0) == (dq >= 0.0)) return false;
  return crossing_inside(k, p, q, dp, dq);
}

double distance(const CrackRect &k, const Vec3 &x)
{
  const Vec3 r = x - k.c;
  const double a = std::max(std::fabs(dot(k.u, r)) - k.hu, 0.0);
  const double b = std::max(std::fabs(dot(k.v, r)) - k.hv, 0.0);
  const double d = dot(k.n, r);
  return std::sqrt(a * a + b * b + d * d);
}

namespace {

// Closed segment p-q against closed rectangle, treating the plane as two-sided (touching counts).
bool segment_touches(const CrackRect &k, const Vec3 &p, const Vec3 &q)
{
  const double dp = dot(k.n, p - k.c), dq = dot(k.n, q - k.c);
  if ((dp > 0.0 && dq > 0.0) || (dp < 0.0 && dq < 0.0)) return false;
  auto inside = [&](const Vec3 &x) {
    const Vec3 r = x - k.c;
    return std::fabs(dot(k.u, r)) <= k.hu && std::fabs(dot(k.v, r)) <= k.hv;
  };
  if (dp != dq) return inside(p + (dp / (dp - dq)) * (q - p));
  // segment lies in the plane: check in 2-D rectangle coordinates
  if (inside(p) || inside(q)) return true;
  auto to2 = [&](const Vec3 &x, double out[2]) {
    out[0] = dot(k.u, x - k.c);
    out[1] = dot(k.v, x - k.c);
  };
  double a[4], corners[4][2] = {{-k.hu, -k.hv}, {k.hu, -k.hv}, {k.hu, k.hv}, {-k.hu, k.hv}};
  to2(p, a);
  to2(q, a + 2);
  for (int e = 0; e < 4; e++) {
    const double b[4] = {corners[e][0], corners[e][1], corners[(e + 1) % 4][0], corners[(e + 1) % 4][1]};
    if (segment_distance_2d(a, b) == 0.0) return true;
  }
  return false;
}

void edges(const CrackRect &k, Vec3 out[4][2])
{
  const Vec3 a = k.hu * k.u, b = k.hv * k.v;
  const Vec3 corner[4] = {k.c - a - b, k.c + a - b, k.c + a + b, k.c - a + b};
  for (int e = 0; e < 4; e++) {
    out[e][0] = corner[e];
    out[e][1] = corner[(e + 1) % 4];
  }
}

double point_segment_2d(double px, double py, const double s[4])
{
  const double dx = s[2] - s[0], dy = s[3] - s[1];
  const double l2 = dx * dx + dy * dy;
  double t = l2 > 0.0 ? ((px - s[0]) * dx + (py - s[1]) * dy) / l2 : 0.0;
  t = std::min(1.0, std::max(0.0, t));
  return std::hypot(px - (s[0] + t * dx), py - (s[1] + t * dy));
}

double orient(double ax, double ay, double bx, double by, double cx, double cy)
{
  return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax);
}

}    // namespace

// Two convex planar polygons meet iff an edge of one touches the other (edges included).
bool rects_intersect(const CrackRect &a, const CrackRect &b)
{
  Vec3 ea[4][2], eb[4][2];
  edges(a, ea);
  edges(b, eb);
  for (int e = 0; e < 4; e++)
    if (segment_touches(b, ea[e][0], ea[e][1]) || segment_touches(a, eb[e][0], eb[e][1])) return true;
  return false;
}

double segment_distance_2d(const double a[4], const double b[4])
{
  const double o1 = orient(a[0], a[1], a[2], a[3], b[0], b[1]);
  const double o2 = orient(a[0], a[1], a[2], a[3], b[2], b[3]);
  const double o3 = orient(b[0], b[1], b[2], b[3], a[0], a[1]);
  const double o4 = orient(b[0], b[1], b[2], b[3], a[2], a[3]);
  if (((o1 > 0 && o2 < 0) || (o1 < 0 && o2 > 0)) && ((o3 > 0 && o4 < 0) || (o3 < 0 && o4 > 0)))
    return 0.0;
  return std::min(std::min(point_segment_2d(a[0], a[1], b), point_segment_2d(a[2], a[3], b)),
                  std::min(point_segment_2d(b[0], b[1], a), point_segment_2d(b[2], b[3], a)));
}

}    // namespace pericrack
