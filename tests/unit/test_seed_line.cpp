#include <gtest/gtest.h>

#include "geometry/crack_cluster.h"
#include "geometry/seed_line.h"

#include <random>

using pericrack::seed_cluster;
using pericrack::seed_cluster_brute;
using pericrack::SeedLine;
using pericrack::Vec3;

TEST(SeedLine, PointSeedIsThePlainPointBitForBit)
{
  const Vec3 a(0.0255, 0.0495, 0.004), p(0.031, 0.0431, 0.001);
  const SeedLine s(a);
  const Vec3 d = p - a;
  EXPECT_EQ(s.distance2(p), dot(d, d));
  EXPECT_EQ(s.distance(p), norm(d));
  Vec3 e = d;
  e.z = 0.0;
  EXPECT_EQ(s.distance2(p, 2), dot(e, e));
  EXPECT_EQ(s.along(p), 0.0);
}

TEST(SeedLine, NearestPointOfTheSegment)
{
  // a notch from its tip (0, 0, 2) up to (0, 20, 2)
  const SeedLine s(Vec3(0, 0, 2), Vec3(0, 20, 2));
  EXPECT_DOUBLE_EQ(s.distance(Vec3(3, 9, 2)), 3.0);     // beside the flank: 3 from the mid-plane
  EXPECT_DOUBLE_EQ(s.along(Vec3(3, 9, 2)), 9.0);        // 9 above the tip
  EXPECT_DOUBLE_EQ(s.distance(Vec3(3, -4, 2)), 5.0);    // below the tip: from the tip (3-4-5)
  EXPECT_DOUBLE_EQ(s.along(Vec3(3, -4, 2)), 0.0);
  EXPECT_DOUBLE_EQ(s.distance(Vec3(0, 26, 2)), 6.0);    // beyond the end: from the end
  EXPECT_DOUBLE_EQ(s.along(Vec3(0, 26, 2)), 20.0);
  // in-plane (thickness z): a point in the bottom layer beside the flank is 3 away, not 3.6
  EXPECT_DOUBLE_EQ(s.distance(Vec3(3, 9, 0), 2), 3.0);
  EXPECT_DOUBLE_EQ(s.distance(Vec3(3, 9, 0)), std::sqrt(13.0));
  // a segment along the left-out axis only is its point a in that plane
  const SeedLine z(Vec3(1, 1, 0), Vec3(1, 1, 8));
  EXPECT_DOUBLE_EQ(z.distance(Vec3(4, 5, 6), 2), 5.0);
  EXPECT_EQ(z.along(Vec3(4, 5, 6), 2), 0.0);
}

TEST(SeedLine, ClusterCapturesAlongTheWholeSegmentAsTheBruteForceDoes)
{
  // a crack 8 above the tip beside the flank: a point seed at the tip misses it, the notch does not
  std::vector<Vec3> p;
  for (int i = 2; i <= 25; i++) p.emplace_back(i, 8 - 0.25 * i, 0);
  const SeedLine tip(Vec3(0, 0, 0)), notch(Vec3(0, 0, 0), Vec3(0, 20, 0));
  EXPECT_TRUE(seed_cluster(p, tip, 1.2, 2.5).members.empty());
  const auto r = seed_cluster(p, notch, 1.2, 2.5);
  EXPECT_EQ(r.members.size(), p.size());
  EXPECT_EQ(r.tip, static_cast<int>(p.size()) - 1);    // farthest from the notch
  // random clouds: the grid and the O(n^2) definition agree for a seed segment
  std::mt19937 gen(7);
  std::uniform_real_distribution<double> u(-10.0, 10.0);
  for (int trial = 0; trial < 20; trial++) {
    std::vector<Vec3> q(300);
    for (Vec3 &v : q) v = Vec3(u(gen), u(gen), 0.2 * u(gen));
    const SeedLine s(Vec3(u(gen), u(gen), 0), Vec3(u(gen), u(gen), 1));
    for (int axis : {-1, 2}) {
      const auto g = seed_cluster(q, s, 1.3, 1.5, nullptr, nullptr, axis);
      const auto b = seed_cluster_brute(q, s, 1.3, 1.5, nullptr, nullptr, axis);
      EXPECT_EQ(g.members, b.members);
      EXPECT_EQ(g.tip, b.tip);
    }
  }
}
