// The crack-bond test against independent constructions (explicit parametrisations).
#include "geometry/crack_rect.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

using namespace pericrack;

namespace {
CrackRect unit_square_z0()    // the square |x|,|y| <= 1 in the plane z = 0
{
  CrackRect k;
  EXPECT_EQ(make_plane(Vec3(0, 0, 0), Vec3(0, 0, 2), Vec3(3, 0, 0), 2.0, 2.0, k), "");
  return k;
}
}    // namespace

TEST(CrackRect, CrossingInsideAndOutside)
{
  const CrackRect k = unit_square_z0();
  EXPECT_TRUE(cuts(k, Vec3(0.5, 0.5, -1), Vec3(0.5, 0.5, 1)));
  EXPECT_FALSE(cuts(k, Vec3(1.5, 0.5, -1), Vec3(1.5, 0.5, 1)));    // misses the finite plane
  EXPECT_FALSE(cuts(k, Vec3(0.5, 0.5, 0.1), Vec3(0.5, 0.5, 1)));   // same side
  // slanted bond crossing at (0.9, 0, 0) from outside the square's footprint
  EXPECT_TRUE(cuts(k, Vec3(0.8, 0, -0.5), Vec3(1.0, 0, 0.5)));
}

TEST(CrackRect, SymmetricAndSideConvention)
{
  const CrackRect k = unit_square_z0();
  // an end on the plane belongs to the + side: cut only towards the - side
  EXPECT_TRUE(cuts(k, Vec3(0, 0, 0), Vec3(0, 0, -1)));
  EXPECT_FALSE(cuts(k, Vec3(0, 0, 0), Vec3(0, 0, 1)));
  EXPECT_FALSE(cuts(k, Vec3(-0.5, 0, 0), Vec3(0.5, 0, 0)));    // lies in the plane
  EXPECT_TRUE(cuts(k, Vec3(1, 1, -1), Vec3(1, 1, 1)));         // through the corner: closed rectangle
  std::mt19937 gen(7);
  std::uniform_real_distribution<double> d(-2, 2);
  for (int t = 0; t < 2000; t++) {
    const Vec3 p(d(gen), d(gen), d(gen)), q(d(gen), d(gen), d(gen));
    EXPECT_EQ(cuts(k, p, q), cuts(k, q, p));
  }
}

TEST(CrackRect, AgainstParametricIntersection)
{
  // random tilted rectangles: compare with solving p + t(q-p) = c + a u + b v by Cramer's rule
  std::mt19937 gen(11);
  std::uniform_real_distribution<double> d(-1, 1);
  int hits = 0;
  for (int t = 0; t < 5000; t++) {
    Vec3 n(d(gen), d(gen), d(gen)), r(d(gen), d(gen), d(gen));
    Vec3 u = cross(n, r);
    CrackRect k;
    ASSERT_EQ(make_plane(Vec3(d(gen), d(gen), d(gen)), n, u, 1.0 + d(gen) * 0.5, 0.8, k), "");
    const Vec3 p(d(gen), d(gen), d(gen)), q(d(gen), d(gen), d(gen));
    const Vec3 e = q - p, w = k.c - p;
    // solve [e, -u, -v] (t, a, b) = w
    const Vec3 mu = (-1.0) * k.u, mv = (-1.0) * k.v;
    const double det = dot(e, cross(mu, mv));
    if (std::fabs(det) < 1e-9) continue;
    const double tt = dot(w, cross(mu, mv)) / det, a = dot(e, cross(w, mv)) / det,
                 b = dot(e, cross(mu, w)) / det;
    const double margin = 1e-9;
    const bool inside = tt > margin && tt < 1 - margin && std::fabs(a) < k.hu - margin && std::fabs(b) < k.hv - margin;
    const bool outside = tt < -margin || tt > 1 + margin || std::fabs(a) > k.hu + margin || std::fabs(b) > k.hv + margin;
    if (inside) {
      EXPECT_TRUE(cuts(k, p, q));
      hits++;
    }
    if (outside) EXPECT_FALSE(cuts(k, p, q));
  }
  EXPECT_GT(hits, 100);
}

TEST(CrackRect, SegmentIsThroughThicknessPlane)
{
  CrackRect k;
  ASSERT_EQ(make_segment(0, 0, 2, 2, -1, 1, k), "");
  EXPECT_NEAR(k.c.x, 1.0, 1e-15);
  EXPECT_NEAR(k.hu, std::sqrt(2.0), 1e-15);
  EXPECT_NEAR(k.hv, 1.0, 1e-15);
  EXPECT_NEAR(k.n.z, 0.0, 1e-15);
  EXPECT_TRUE(cuts(k, Vec3(1, 0, 0.9), Vec3(0, 1, 0.9)));      // crosses the diagonal at (0.5,0.5)
  EXPECT_FALSE(cuts(k, Vec3(1, 0, 1.1), Vec3(0, 1, 1.1)));     // above zhi
  EXPECT_FALSE(cuts(k, Vec3(3, 2, 0), Vec3(2, 3, 0)));         // beyond the segment's end
}

TEST(CrackRect, BadInputMessages)
{
  CrackRect k;
  EXPECT_NE(make_plane(Vec3(0, 0, 0), Vec3(0, 0, 0), Vec3(1, 0, 0), 1, 1, k).find("zero"), std::string::npos);
  EXPECT_NE(make_plane(Vec3(0, 0, 0), Vec3(0, 0, 1), Vec3(0, 1, 1), 1, 1, k).find("perpendicular"), std::string::npos);
  EXPECT_NE(make_plane(Vec3(0, 0, 0), Vec3(0, 0, 1), Vec3(1, 0, 0), 0, 1, k).find("positive"), std::string::npos);
  EXPECT_NE(make_plane(Vec3(0, 0, 0), Vec3(0, 0, 1), Vec3(1, 0, 0), -1, 1, k).find("positive"), std::string::npos);
  EXPECT_NE(make_segment(0, 0, 0, 0, 0, 1, k).find("zero length"), std::string::npos);
  EXPECT_NE(make_segment(0, 0, 1, 0, 1, 1, k).find("zhi"), std::string::npos);
  EXPECT_NE(make_segment(0, 0, NAN, 0, 0, 1, k).find("non-finite"), std::string::npos);
}

TEST(CrackRect, RectsIntersectAndSegmentDistance)
{
  CrackRect a, b, c, d;
  ASSERT_EQ(make_segment(0, 0, 2, 0, 0, 1, a), "");
  ASSERT_EQ(make_segment(1, -1, 1, 1, 0, 1, b), "");     // crosses a
  ASSERT_EQ(make_segment(3, -1, 3, 1, 0, 1, c), "");     // beyond a's end
  ASSERT_EQ(make_segment(1, -1, 1, 1, 2, 3, d), "");     // above a
  EXPECT_TRUE(rects_intersect(a, b));
  EXPECT_FALSE(rects_intersect(a, c));
  EXPECT_FALSE(rects_intersect(a, d));
  EXPECT_DOUBLE_EQ(segment_distance_2d(a.seg(), b.seg()), 0.0);
  EXPECT_DOUBLE_EQ(segment_distance_2d(a.seg(), c.seg()), 1.0);
  const double e[4] = {0, 1, 2, 3};
  EXPECT_DOUBLE_EQ(segment_distance_2d(a.seg(), e), 1.0);
}

TEST(CrackRect, DistanceToRectangle)
{
  CrackRect k;
  ASSERT_EQ(make_plane(Vec3(0, 0, 0), Vec3(0, 0, 1), Vec3(1, 0, 0), 2.0, 4.0, k), "");
  EXPECT_DOUBLE_EQ(distance(k, Vec3(0.5, 1, 3)), 3.0);                   // above the face
  EXPECT_DOUBLE_EQ(distance(k, Vec3(4, 0, 0)), 3.0);                     // beyond the u edge
  EXPECT_DOUBLE_EQ(distance(k, Vec3(4, 6, 0)), std::hypot(3.0, 4.0));    // beyond a corner
  EXPECT_DOUBLE_EQ(distance(k, Vec3(1, 2, 0)), 0.0);                     // on the corner
}

TEST(CrackRect, AxesOfAnyScaleGiveTheSameRectangle)
{
  // 0 1e200 0 overflows |u|^2 and 1e-200 underflows it: both must be the axis 0 1 0
  CrackRect ref, big, tiny;
  ASSERT_EQ(make_plane(Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), 2.0, 4.0, ref), "");
  ASSERT_EQ(make_plane(Vec3(0, 0, 0), Vec3(1e200, 0, 0), Vec3(0, 1e200, 0), 2.0, 4.0, big), "");
  ASSERT_EQ(make_plane(Vec3(0, 0, 0), Vec3(1e-200, 0, 0), Vec3(0, 3e-300, 0), 2.0, 4.0, tiny), "");
  for (const CrackRect *k : {&big, &tiny})
    for (int c = 0; c < 3; c++) {
      EXPECT_EQ(k->n[c], ref.n[c]);
      EXPECT_EQ(k->u[c], ref.u[c]);
      EXPECT_EQ(k->v[c], ref.v[c]);
    }
  // a bond beyond the rectangle's u extent is not cut, however the axis was scaled
  EXPECT_FALSE(cuts(big, Vec3(-0.5, 1.5, 0), Vec3(0.5, 1.5, 0)));
  EXPECT_TRUE(cuts(big, Vec3(-0.5, 0.5, 0), Vec3(0.5, 0.5, 0)));
  // an oblique axis: its direction, bit for bit, at every scale where |u| does not overflow
  CrackRect a, b;
  ASSERT_EQ(make_plane(Vec3(0, 0, 0), Vec3(0, 0, 1), Vec3(3, 7, 0), 1.0, 1.0, a), "");
  ASSERT_EQ(make_plane(Vec3(0, 0, 0), Vec3(0, 0, 1), Vec3(3e150, 7e150, 0), 1.0, 1.0, b), "");
  EXPECT_NEAR(a.u[0], 3 / std::sqrt(58.0), 1e-16);
  EXPECT_NEAR(b.u[0], a.u[0], 1e-16);
}

TEST(Vec3, UnitVectorOfAnyScale)
{
  Vec3 u;
  ASSERT_TRUE(unit_vector(Vec3(0, 1e200, 0), u));
  EXPECT_EQ(u.y, 1.0);
  ASSERT_TRUE(unit_vector(Vec3(3e-310, 4e-310, 0), u));    // subnormal components
  EXPECT_NEAR(u.x, 0.6, 1e-12);
  EXPECT_NEAR(u.y, 0.8, 1e-12);
  EXPECT_FALSE(unit_vector(Vec3(0, 0, 0), u));
  EXPECT_FALSE(unit_vector(Vec3(INFINITY, 0, 0), u));
  EXPECT_FALSE(unit_vector(Vec3(NAN, 1, 0), u));
  // bit for bit a / |a| in the ordinary range
  const Vec3 a(0.3, -1.7, 2.9);
  ASSERT_TRUE(unit_vector(a, u));
  const double n = std::sqrt(dot(a, a));
  EXPECT_EQ(u.x, (1.0 / n) * a.x);
  EXPECT_EQ(u.y, (1.0 / n) * a.y);
  EXPECT_EQ(u.z, (1.0 / n) * a.z);
}
