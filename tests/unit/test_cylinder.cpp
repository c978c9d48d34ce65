// The cylinder geometry against independent constructions: brute-force distance to a densely
// sampled surface, explicit surface membership, and the sign of small steps along the normal.
#include "geometry/cylinder.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

using namespace pericrack;

namespace {

double coord(const Vec3 &v, int k) { return k == 0 ? v.x : (k == 1 ? v.y : v.z); }

// a point given in the cylinder's own frame (t along the axis, u, w transverse) in box axes
Vec3 from_frame(const Cylinder &c, double t, double u, double w)
{
  double e[3];
  e[c.axis] = t;
  e[(c.axis + 1) % 3] = u;
  e[(c.axis + 2) % 3] = w;
  return c.c + Vec3(e[0], e[1], e[2]);
}

// surface samples by the parametrisation of the two disks and the mantle
std::vector<Vec3> sample_surface(const Cylinder &c, int n)
{
  std::vector<Vec3> s;
  const double pi = std::acos(-1.0);
  for (int i = 0; i <= n; i++)
    for (int j = 0; j < 4 * n; j++) {
      const double phi = 2.0 * pi * j / (4 * n);
      const double rr = c.r * i / n, t = -c.h + 2.0 * c.h * i / n;
      s.push_back(from_frame(c, c.h, rr * std::cos(phi), rr * std::sin(phi)));
      s.push_back(from_frame(c, -c.h, rr * std::cos(phi), rr * std::sin(phi)));
      s.push_back(from_frame(c, t, c.r * std::cos(phi), c.r * std::sin(phi)));
    }
  return s;
}

bool on_surface(const Cylinder &c, const Vec3 &p, double tol)
{
  const Vec3 d = p - c.c;
  const double t = coord(d, c.axis), u = coord(d, (c.axis + 1) % 3), w = coord(d, (c.axis + 2) % 3);
  const double rho = std::hypot(u, w);
  const bool face = std::fabs(std::fabs(t) - c.h) <= tol && rho <= c.r + tol;
  const bool side = std::fabs(rho - c.r) <= tol && std::fabs(t) <= c.h + tol;
  return face || side;
}

}    // namespace

TEST(Cylinder, RejectsBadInput)
{
  Cylinder c;
  EXPECT_NE(make_cylinder(3, Vec3(0, 0, 0), 1, 1, c), "");
  EXPECT_NE(make_cylinder(-1, Vec3(0, 0, 0), 1, 1, c), "");
  EXPECT_NE(make_cylinder(0, Vec3(0, 0, 0), 0, 1, c), "");
  EXPECT_NE(make_cylinder(0, Vec3(0, 0, 0), 1, -2, c), "");
  EXPECT_NE(make_cylinder(0, Vec3(NAN, 0, 0), 1, 1, c), "");
  EXPECT_NE(make_cylinder(0, Vec3(0, 0, 0), INFINITY, 1, c), "");
  EXPECT_EQ(make_cylinder(2, Vec3(1, 2, 3), 0.5, 4, c), "");
  EXPECT_DOUBLE_EQ(c.h, 2.0);
}

TEST(Cylinder, InsideMatchesExplicitInequalities)
{
  std::mt19937 gen(3);
  std::uniform_real_distribution<double> d(-3, 3);
  for (int axis = 0; axis < 3; axis++) {
    Cylinder c;
    ASSERT_EQ(make_cylinder(axis, Vec3(0.3, -0.2, 0.1), 1.5, 2.0, c), "");
    for (int k = 0; k < 20000; k++) {
      const Vec3 p(d(gen), d(gen), d(gen));
      const Vec3 q = p - c.c;
      const double t = coord(q, axis), u = coord(q, (axis + 1) % 3), w = coord(q, (axis + 2) % 3);
      const bool expect = std::fabs(t) < 1.0 && u * u + w * w < 2.25;
      EXPECT_EQ(inside(c, p), expect);
      EXPECT_EQ(penetration(c, p) > 0.0, expect);
    }
  }
  Cylinder c;
  ASSERT_EQ(make_cylinder(0, Vec3(0, 0, 0), 1, 2, c), "");
  EXPECT_FALSE(inside(c, Vec3(1.0, 0, 0)));    // on a face: touching, not inside
  EXPECT_FALSE(inside(c, Vec3(0, 1.0, 0)));    // on the side
  EXPECT_TRUE(inside(c, Vec3(0, 0, 0)));
}

TEST(Cylinder, NearestSurfaceAgainstBruteForce)
{
  std::mt19937 gen(5);
  for (int axis = 0; axis < 3; axis++) {
    Cylinder c;
    ASSERT_EQ(make_cylinder(axis, Vec3(-1, 2, 0.5), 0.8, 3.0, c), "");
    const std::vector<Vec3> surf = sample_surface(c, 60);
    std::uniform_real_distribution<double> ut(-c.h, c.h), ur(0, 1), uphi(0, 2 * std::acos(-1.0));
    for (int k = 0; k < 300; k++) {
      const double rr = c.r * std::sqrt(ur(gen)), phi = uphi(gen);
      const Vec3 p = from_frame(c, ut(gen), rr * std::cos(phi), rr * std::sin(phi));
      const SurfaceHit s = nearest_surface(c, p);
      double best = 1e300;
      for (const Vec3 &q : surf) best = std::min(best, norm(q - p));
      // the exact minimum is at most the sampled one, and not below it by more than the sampling
      EXPECT_LE(s.depth, best + 1e-12);
      EXPECT_GE(s.depth, best - 0.05);
      EXPECT_TRUE(on_surface(c, s.point, 1e-12));
      EXPECT_NEAR(norm(s.point - p), s.depth, 1e-12);
      EXPECT_NEAR(norm(s.normal), 1.0, 1e-14);
      // outward: a small step out along the normal leaves the body, a step in enters it
      EXPECT_FALSE(inside(c, s.point + 1e-6 * s.normal));
      EXPECT_TRUE(inside(c, s.point + (-1e-6) * s.normal) || s.depth < 1e-6);
      // the point moved back along the normal by depth lands on the surface point
      EXPECT_NEAR(norm(p + s.depth * s.normal - s.point), 0.0, 1e-12);
    }
  }
}

TEST(Cylinder, FaceSideAndAxisCases)
{
  Cylinder c;
  ASSERT_EQ(make_cylinder(1, Vec3(0, 0, 0), 2.0, 2.0, c), "");    // axis y, faces at y = +-1
  SurfaceHit s = nearest_surface(c, Vec3(0.5, 0.9, 0.0));
  EXPECT_TRUE(s.face);
  EXPECT_NEAR(s.depth, 0.1, 1e-15);
  EXPECT_DOUBLE_EQ(s.normal.y, 1.0);
  s = nearest_surface(c, Vec3(0.5, -0.7, 0.0));
  EXPECT_DOUBLE_EQ(s.normal.y, -1.0);
  EXPECT_NEAR(s.point.y, -1.0, 1e-15);
  EXPECT_NEAR(s.point.x, 0.5, 1e-15);
  s = nearest_surface(c, Vec3(0.0, 0.0, 1.8));    // near the side, normal along +z
  EXPECT_FALSE(s.face);
  EXPECT_NEAR(s.depth, 0.2, 1e-15);
  EXPECT_NEAR(s.normal.z, 1.0, 1e-15);
  EXPECT_NEAR(s.point.z, 2.0, 1e-15);
  // long thin cylinder, point on the axis: the side is nearest, any transverse direction is fine
  ASSERT_EQ(make_cylinder(0, Vec3(0, 0, 0), 0.5, 10.0, c), "");
  s = nearest_surface(c, Vec3(1.0, 0.0, 0.0));
  EXPECT_FALSE(s.face);
  EXPECT_NEAR(s.depth, 0.5, 1e-15);
  EXPECT_NEAR(norm(s.normal), 1.0, 1e-15);
  EXPECT_NEAR(s.normal.x, 0.0, 1e-15);
  // outside points have no depth
  EXPECT_EQ(nearest_surface(c, Vec3(6.0, 0.0, 0.0)).depth, 0.0);
  EXPECT_EQ(penetration(c, Vec3(0.0, 0.6, 0.0)), 0.0);
}

TEST(Cylinder, BoundingBoxEnclosesSurface)
{
  for (int axis = 0; axis < 3; axis++) {
    Cylinder c;
    ASSERT_EQ(make_cylinder(axis, Vec3(1, -1, 2), 0.7, 1.3, c), "");
    const Vec3 lo = c.lo(), hi = c.hi();
    double mn[3] = {1e300, 1e300, 1e300}, mx[3] = {-1e300, -1e300, -1e300};
    for (const Vec3 &q : sample_surface(c, 40))
      for (int k = 0; k < 3; k++) {
        mn[k] = std::min(mn[k], coord(q, k));
        mx[k] = std::max(mx[k], coord(q, k));
      }
    for (int k = 0; k < 3; k++) {    // tight: sampled extremes reach the box
      EXPECT_NEAR(mn[k], coord(lo, k), 1e-12);
      EXPECT_NEAR(mx[k], coord(hi, k), 1e-12);
    }
    EXPECT_TRUE(box_near(c, Vec3(1.6, -1.1, 1.9), Vec3(5, 5, 5), 0.0));
    EXPECT_FALSE(box_near(c, Vec3(10, 10, 10), Vec3(11, 11, 11), 0.5));
    // a box just beyond the extent is reached only with a margin
    Vec3 blo = hi + Vec3(0.1, 0.1, 0.1);
    EXPECT_FALSE(box_near(c, blo, blo + Vec3(1, 1, 1), 0.05));
    EXPECT_TRUE(box_near(c, blo, blo + Vec3(1, 1, 1), 0.15));
  }
}
