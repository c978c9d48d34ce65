#include <gtest/gtest.h>

#include "geometry/crack_path.h"

#include <algorithm>
#include <cmath>

using pericrack::crack_path;
using pericrack::PathOptions;
using pericrack::PathResult;
using pericrack::SeedLine;
using pericrack::Vec3;

namespace {

PathOptions opts(double branch_min = 6.0)
{
  PathOptions o;
  o.spacing = 1.0;
  o.link = 1.5;
  o.capture = 2.5;
  o.resample = 3.0;
  o.branch_min = branch_min;
  return o;
}

// Through-thickness mode over 5 layers (z = 0..4): a column is through with 3 of them.
PathOptions through_opts()
{
  PathOptions o = opts();
  o.axis = 2;
  o.through = 3;
  return o;
}

// ... with the tip farthest along +x
const Vec3 EX(1, 0, 0);
PathOptions through_along_x()
{
  PathOptions o = through_opts();
  o.dir = &EX;
  return o;
}

// Lattice points within half-width w of the segment a-b (in the z = 0 plane), nz layers.
std::vector<Vec3> band(Vec3 a, Vec3 b, double w, int nz = 1)
{
  std::vector<Vec3> p;
  const Vec3 d = b - a;
  const double L = norm(d);
  for (int x = -60; x <= 60; x++)
    for (int y = -60; y <= 60; y++) {
      const Vec3 q(x, y, 0);
      const double t = std::max(0.0, std::min(L, dot(q - a, (1.0 / L) * d)));
      const Vec3 foot = a + (t / L) * d;
      if (norm(q - foot) <= w)
        for (int z = 0; z < nz; z++) p.emplace_back(x, y, z);
    }
  return p;
}

}    // namespace

TEST(CrackPath, StraightBandAtAnAngleHasItsTrueLength)
{
  // a band three points wide at 30 degrees, 40 spacings long: a lattice path zig-zags (octile
  // length about 8 % longer at this angle), the resampled one does not
  const double L = 40.0, a = M_PI / 6;
  const Vec3 end(L * std::cos(a), L * std::sin(a), 0);
  const PathResult r = crack_path(band(Vec3(0, 0, 0), end, 1.0), Vec3(0, 0, 0), opts());
  ASSERT_TRUE(r.found);
  // the tip is a lattice point within one spacing of the band's end
  EXPECT_LT(norm(r.tip - end), 1.5);
  EXPECT_NEAR(r.length, norm(r.tip), 0.02 * L);
  EXPECT_EQ(r.branches, 1);
  EXPECT_EQ(r.branch_points, 0);
}

TEST(CrackPath, CurvedCrackIsLongerThanItsChord)
{
  // a quarter circle of radius 30 about (0, 30): arc 47.1, chord 42.4
  std::vector<Vec3> p;
  for (int x = -40; x <= 40; x++)
    for (int y = -40; y <= 40; y++) {
      const double rr = std::hypot(x, y - 30.0);
      if (std::abs(rr - 30.0) <= 1.0 && x >= 0 && y <= 30) p.emplace_back(x, y, 0);
    }
  PathOptions o = opts();
  const PathResult r = crack_path(p, Vec3(0, 0, 0), o);
  ASSERT_TRUE(r.found);
  EXPECT_NEAR(r.length, 0.5 * M_PI * 30.0, 0.03 * 47.1);
  EXPECT_GT(r.length, 1.05 * norm(r.tip));
}

TEST(CrackPath, YShapeHasTwoBranchesAndOneBranchPoint)
{
  // stem from the seed to (20, 0), then two arms of 15 at +-35 degrees
  std::vector<Vec3> p = band(Vec3(0, 0, 0), Vec3(20, 0, 0), 1.0);
  const double a = 35.0 * M_PI / 180.0;
  for (int s : {-1, 1}) {
    auto arm = band(Vec3(20, 0, 0), Vec3(20 + 15 * std::cos(a), s * 15 * std::sin(a), 0), 1.0);
    p.insert(p.end(), arm.begin(), arm.end());
  }
  const PathResult r = crack_path(p, Vec3(0, 0, 0), opts());
  EXPECT_EQ(r.branches, 2);
  EXPECT_EQ(r.branch_points, 1);
  // without the arms: one branch, none from the band's own width
  const PathResult s = crack_path(band(Vec3(0, 0, 0), Vec3(20, 0, 0), 1.5), Vec3(0, 0, 0), opts());
  EXPECT_EQ(s.branches, 1);
  EXPECT_EQ(s.branch_points, 0);
}

TEST(CrackPath, ShortSideTwigIsNotABranch)
{
  std::vector<Vec3> p = band(Vec3(0, 0, 0), Vec3(30, 0, 0), 1.0);
  auto twig = band(Vec3(15, 0, 0), Vec3(15, 4, 0), 0.5);    // 3 spacings beyond the band
  p.insert(p.end(), twig.begin(), twig.end());
  EXPECT_EQ(crack_path(p, Vec3(0, 0, 0), opts()).branches, 1);
  EXPECT_EQ(crack_path(p, Vec3(0, 0, 0), opts(2.5)).branches, 2);
}

TEST(CrackPath, ThroughThicknessIgnoresSurfaceOnlyDamage)
{
  // cracked through all 5 layers up to x = 10, then only the top and bottom layers up to x = 25
  std::vector<Vec3> p = band(Vec3(0, 0, 0), Vec3(10, 0, 0), 0.5, 5);
  for (int x = 11; x <= 25; x++)
    for (int z : {0, 4}) p.emplace_back(x, 0, z);
  PathOptions o = through_opts();    // most of 5 layers
  const Vec3 seed(0, 0, 2);
  const PathResult r = crack_path(p, seed, o);
  ASSERT_TRUE(r.found);
  EXPECT_DOUBLE_EQ(r.tip.x, 10.0);
  EXPECT_DOUBLE_EQ(r.tip.z, 2.0);    // in the seed's plane
  EXPECT_NEAR(r.length, 10.0, 1e-12);
  // as plain 3-D points the surface particles carry the tip to x = 25
  o.axis = -1;
  EXPECT_DOUBLE_EQ(crack_path(p, seed, o).tip.x, 25.0);
}

TEST(CrackPath, PathPassesColumnsNotYetThroughAndStartsAtTheSeed)
{
  // through all 5 layers from x = 3 to 10 and from 14 to 30; x = 11..13 only in 2 layers (a front
  // that is not through there yet, e.g. where it joined a crack ahead): the tip is at x = 30
  std::vector<Vec3> p = band(Vec3(3, 0, 0), Vec3(10, 0, 0), 0.5, 5);
  auto far = band(Vec3(14, 0, 0), Vec3(30, 0, 0), 0.5, 5);
  p.insert(p.end(), far.begin(), far.end());
  for (int x = 0; x <= 13; x++)
    if (x < 3 || x > 10)
      for (int z : {1, 2}) p.emplace_back(x, 0, z);
  const PathOptions o = through_opts();
  const PathResult r = crack_path(p, Vec3(0, 0, 2), o);
  ASSERT_TRUE(r.found);    // rooted at the seed's column (x = 0), cracked in 2 layers only
  EXPECT_DOUBLE_EQ(r.tip.x, 30.0);
  EXPECT_NEAR(r.length, 30.0, 1e-12);
  EXPECT_DOUBLE_EQ(r.polyline.front().x, 0.0);
}

TEST(CrackPath, CrackStartingInTheSurfaceLayersIsRootedAtTheSeed)
{
  // issue 13's untracked cracks: cracked at the seed in the top and bottom layers only up to
  // x = 6, through all 5 layers from x = 7 to 30. The first through column is 7 spacings from the
  // seed, beyond capture + link (4): the path still starts at the seed and ends at x = 30
  std::vector<Vec3> p = band(Vec3(7, 0, 0), Vec3(30, 0, 0), 0.5, 5);
  for (int x = 0; x <= 6; x++)
    for (int z : {0, 4}) p.emplace_back(x, 0, z);
  const PathOptions o = through_opts();
  const PathResult r = crack_path(p, Vec3(0, 0, 2), o);
  ASSERT_TRUE(r.found);
  EXPECT_DOUBLE_EQ(r.polyline.front().x, 0.0);
  EXPECT_DOUBLE_EQ(r.tip.x, 30.0);
  EXPECT_NEAR(r.length, 30.0, 1e-12);
  // without any through column the root is found but the crack has no length yet
  std::vector<Vec3> q;
  for (int x = 0; x <= 12; x++)
    for (int z : {0, 4}) q.emplace_back(x, 0, z);
  const PathResult s = crack_path(q, Vec3(0, 0, 2), o);
  EXPECT_EQ(s.length, 0.0);
  EXPECT_DOUBLE_EQ(s.tip.x, 0.0);
}

TEST(CrackPath, NoRootNearTheSeedMeansNoPath)
{
  const PathResult r = crack_path(band(Vec3(10, 0, 0), Vec3(20, 0, 0), 0.5), Vec3(0, 0, 0), opts());
  EXPECT_FALSE(r.found);
  EXPECT_EQ(r.length, 0.0);
  EXPECT_EQ(r.branches, 0);
}

TEST(CrackPath, SameAnswerForAnyOrderOfEqualPoints)
{
  auto p = band(Vec3(0, 0, 0), Vec3(25, 10, 0), 1.2);
  const PathResult a = crack_path(p, Vec3(0, 0, 0), opts());
  std::reverse(p.begin(), p.end());
  const PathResult b = crack_path(p, Vec3(0, 0, 0), opts());
  EXPECT_DOUBLE_EQ(a.length, b.length);
  EXPECT_EQ(a.branches, b.branches);
}

TEST(CrackPath, SeedHalfASpacingOffTheLatticeKeepsTheColumnsLinked)
{
  // the Kalthoff-Winkler seed: mid-slot and on the slot's bottom face, half a spacing off the
  // lattice in x and y, with lattice sites at k x 1 mm in metres (their round-off included).
  // Cells keyed from the seed put every site within round-off of a cell boundary: columns shared
  // cells, links were lost and the path stopped after a few millimetres (issue 13's untracked
  // and shortened cracks). A band 3 rows wide, 5 layers, from x = 26 to 90 mm along y = 49 mm.
  const double h = 0.001;
  std::vector<Vec3> p;
  for (int i = 26; i <= 90; i++)
    for (int j = 48; j <= 50; j++)
      for (int k = 0; k < 5; k++) p.emplace_back(i * h, j * h, k * h);
  PathOptions o = through_opts();
  o.spacing = h, o.link = 1.5 * h, o.capture = 2.5 * h, o.resample = 3.015 * h, o.branch_min = 6.03 * h;
  const Vec3 dir(1, 0, 0);
  o.dir = &dir;
  const PathResult r = crack_path(p, Vec3(0.5 * (0.025 + 0.026), 0.0495, 0.002), o);    // as the deck computes it
  ASSERT_TRUE(r.found);
  EXPECT_EQ(r.nodes, 65 * 3);
  EXPECT_NEAR(r.tip.x, 0.090, 1e-12);
  EXPECT_NEAR(r.length, 0.090 - 0.026, 1.5 * h);
}

TEST(CrackPath, SmallDamageZoneBesideTheSeedDoesNotHideTheMacroCrack)
{
  // two cracks touch the seed's capture: a small zone at the seed itself (through, 3 spacings
  // towards -x) and the macro-crack 3 spacings away (through, to x = 40). Nearest-root rules took
  // the small zone and reported a crack of 2 spacings; the macro-crack reaches farthest
  std::vector<Vec3> p = band(Vec3(0, 0, 0), Vec3(-2, 0, 0), 0.5, 5);
  auto macro = band(Vec3(0, -3, 0), Vec3(40, -3, 0), 0.5, 5);
  p.insert(p.end(), macro.begin(), macro.end());
  PathOptions o = through_opts();
  const Vec3 dir(1, 0, 0);
  o.dir = &dir;
  const PathResult r = crack_path(p, Vec3(0, 0, 2), o);
  ASSERT_TRUE(r.found);
  EXPECT_DOUBLE_EQ(r.tip.x, 40.0);
  EXPECT_DOUBLE_EQ(r.polyline.front().x, 0.0);
  EXPECT_DOUBLE_EQ(r.polyline.front().y, -3.0);
  EXPECT_NEAR(r.length, 40.0, 1e-12);
}

TEST(CrackPath, SeedLineCrackFromTheNotchFlankIsTheNotchsCrack)
{
  // the notch runs from its tip (0, 0) up along +y; the tip's own crack stops after 3 spacings
  // (shielded), the macro-crack starts on the flank 9 above the tip and runs 32 spacings to (30, -5)
  std::vector<Vec3> p = band(Vec3(1, 0, 0), Vec3(4, 0, 0), 0.5, 5);
  const auto flank = band(Vec3(1, 9, 0), Vec3(30, -5, 0), 0.5, 5);
  p.insert(p.end(), flank.begin(), flank.end());
  const PathOptions o = through_along_x();
  const Vec3 tip(0, 0, 2);
  // seeded at the tip only: the arrested tip crack
  const PathResult t = crack_path(p, tip, o);
  ASSERT_TRUE(t.found);
  EXPECT_DOUBLE_EQ(t.tip.x, 4.0);
  EXPECT_DOUBLE_EQ(t.root_along, 0.0);
  // seeded along the notch: the flank crack, rooted where it leaves the flank
  const PathResult r = crack_path(p, SeedLine(tip, Vec3(0, 20, 2)), o);
  ASSERT_TRUE(r.found);
  EXPECT_DOUBLE_EQ(r.root.x, 1.0);
  EXPECT_DOUBLE_EQ(r.root.y, 9.0);
  EXPECT_DOUBLE_EQ(r.root.z, 2.0);    // in the seed's plane
  EXPECT_NEAR(r.root_along, 9.0, 1e-12);
  EXPECT_DOUBLE_EQ(r.tip.x, 30.0);
  EXPECT_DOUBLE_EQ(r.tip.y, -5.0);
  EXPECT_NEAR(r.length, norm(Vec3(29, -14, 0)), 0.02 * 32.2);
  EXPECT_EQ(r.branches, 1);
  // against an earlier root: the tip crack's is another crack, the flank crack's own the same
  PathOptions q = o;
  q.previous_root = &t.root;
  EXPECT_FALSE(crack_path(p, SeedLine(tip, Vec3(0, 20, 2)), q).same_crack);
  q.previous_root = &r.root;
  EXPECT_TRUE(crack_path(p, SeedLine(tip, Vec3(0, 20, 2)), q).same_crack);
}

TEST(CrackPath, SeedLineFlankCrackWhoseRootStaysInTheSurfaceLayers)
{
  // the flank crack is cracked only in the top and bottom layers for its first 5 spacings, then
  // through: it is rooted on the flank (at its first column), not where it is first through
  std::vector<Vec3> p;
  for (const Vec3 &q : band(Vec3(1, 9, 0), Vec3(6, 7, 0), 0.5, 5))
    if (q.z == 0 || q.z == 4) p.push_back(q);
  const auto through = band(Vec3(7, 7, 0), Vec3(30, -5, 0), 0.5, 5);
  p.insert(p.end(), through.begin(), through.end());
  const PathOptions o = through_along_x();
  const PathResult r = crack_path(p, SeedLine(Vec3(0, 0, 2), Vec3(0, 20, 2)), o);
  ASSERT_TRUE(r.found);
  EXPECT_DOUBLE_EQ(r.root.x, 1.0);
  EXPECT_DOUBLE_EQ(r.root.y, 9.0);
  EXPECT_DOUBLE_EQ(r.tip.x, 30.0);
  // the two legs' length, to the lattice's resolution at the ends and at the kink
  EXPECT_NEAR(r.length, norm(Vec3(5, -2, 0)) + norm(Vec3(23, -12, 0)), 1.5);
  // seeded at the tip only, nothing of it is within capture: no path
  EXPECT_FALSE(crack_path(p, Vec3(0, 0, 2), o).found);
}

TEST(CrackPath, SeedLineAnySeedPositionKeepsThePath)
{
  // the same crack seeded on the lattice, half a spacing off in x, in y, in both, and on the
  // notch segment shifted half a spacing: the same nodes, tip and length
  const std::vector<Vec3> p = band(Vec3(1, 0, 0), Vec3(30, -12, 0), 0.5, 5);
  const PathOptions o = through_along_x();
  const PathResult ref = crack_path(p, Vec3(0, 0, 2), o);
  ASSERT_TRUE(ref.found);
  EXPECT_DOUBLE_EQ(ref.tip.x, 30.0);
  for (const SeedLine &s : {SeedLine(Vec3(0.5, 0, 2)), SeedLine(Vec3(0, 0.5, 2)), SeedLine(Vec3(0.5, -0.5, 2.5)),
                            SeedLine(Vec3(0.5, 0.5, 2), Vec3(0.5, 10.5, 2))}) {
    const PathResult r = crack_path(p, s, o);
    ASSERT_TRUE(r.found);
    EXPECT_EQ(r.nodes, ref.nodes);
    EXPECT_DOUBLE_EQ(r.tip.x, ref.tip.x);
    EXPECT_DOUBLE_EQ(r.tip.y, ref.tip.y);
    EXPECT_NEAR(r.length, ref.length, 1.5);
  }
}
