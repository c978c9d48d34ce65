// Random micro-crack populations: reproducible, inside the region, honouring spacing/exclusion.
#include "geometry/crack_population.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

using namespace pericrack;

namespace {
PopulationSpec box_spec(long count, uint64_t seed)
{
  PopulationSpec s;
  s.count = count;
  s.len_lo = 0.5;
  s.len_hi = 1.0;
  s.ang_lo = 30;
  s.ang_hi = 60;
  s.zlo = 0;
  s.zhi = 1;
  s.seed = seed;
  s.box_lo[0] = 0;
  s.box_hi[0] = 20;
  s.box_lo[1] = 0;
  s.box_hi[1] = 10;
  return s;
}
auto in_box = [](double x, double y, double) { return x >= 0 && x <= 20 && y >= 0 && y <= 10; };
auto nothing = [](double, double, double) { return false; };
}    // namespace

TEST(Population, SameSeedSameCracksOtherSeedOther)
{
  auto a = place_population(box_spec(40, 5), {}, in_box, nothing);
  auto b = place_population(box_spec(40, 5), {}, in_box, nothing);
  auto c = place_population(box_spec(40, 6), {}, in_box, nothing);
  ASSERT_EQ(a.error, "");
  ASSERT_EQ(a.cracks.size(), 40u);
  for (size_t i = 0; i < a.cracks.size(); i++)
    for (int k = 0; k < 6; k++) EXPECT_EQ(a.cracks[i].seg()[k], b.cracks[i].seg()[k]);
  EXPECT_NE(a.cracks[0].seg()[0], c.cracks[0].seg()[0]);
}

TEST(Population, LengthAngleCentreAndNoCrossing)
{
  auto r = place_population(box_spec(60, 9), {}, in_box, nothing);
  ASSERT_EQ(r.error, "");
  const double deg = std::acos(-1.0) / 180;
  for (size_t i = 0; i < r.cracks.size(); i++) {
    const double *s = r.cracks[i].seg();
    const double len = std::hypot(s[2] - s[0], s[3] - s[1]);
    EXPECT_GE(len, 0.5 - 1e-12);
    EXPECT_LE(len, 1.0 + 1e-12);
    const double ang = std::atan2(s[3] - s[1], s[2] - s[0]);
    EXPECT_GE(ang, 30 * deg - 1e-9);
    EXPECT_LE(ang, 60 * deg + 1e-9);
    EXPECT_TRUE(in_box(0.5 * (s[0] + s[2]), 0.5 * (s[1] + s[3]), 0.5));
    for (size_t j = 0; j < i; j++) EXPECT_GT(segment_distance_2d(s, r.cracks[j].seg()), 0.0);
  }
}

TEST(Population, SpacingAndExclusionAndExisting)
{
  PopulationSpec s = box_spec(30, 2);
  s.spacing = 0.8;
  std::vector<CrackRect> notch(1);
  ASSERT_EQ(make_segment(10, 0, 10, 6, 0, 1, notch[0]), "");
  auto excl = [](double x, double y, double) { return std::hypot(x - 5, y - 5) < 2.0; };
  auto r = place_population(s, notch, in_box, excl);
  ASSERT_EQ(r.error, "");
  for (size_t i = 0; i < r.cracks.size(); i++) {
    const double *a = r.cracks[i].seg();
    EXPECT_GE(segment_distance_2d(a, notch[0].seg()), 0.8);
    for (int t = 0; t <= 100; t++) {    // independent dense probe of the exclusion disc
      const double f = t / 100.0;
      EXPECT_GE(std::hypot(a[0] + f * (a[2] - a[0]) - 5, a[1] + f * (a[3] - a[1]) - 5), 2.0 - 0.02);
    }
    for (size_t j = 0; j < i; j++) EXPECT_GE(segment_distance_2d(a, r.cracks[j].seg()), 0.8);
  }
}

TEST(Population, CentresLeftOfAndBelowTheOriginHonourSpacing)
{
  // the neighbour hash keys negative cell indices: under UBSan (tools/sanitize.sh) a signed left
  // shift of them aborts this test; the spacing is checked over all pairs, not through the hash
  PopulationSpec s = box_spec(40, 11);
  s.spacing = 0.6;
  s.box_lo[0] = -10; s.box_hi[0] = 10; s.box_lo[1] = -5; s.box_hi[1] = 5;
  auto centred = [](double x, double y, double) { return std::fabs(x) <= 10 && std::fabs(y) <= 5; };
  auto r = place_population(s, {}, centred, nothing);
  ASSERT_EQ(r.error, "");
  int left_below = 0;
  for (size_t i = 0; i < r.cracks.size(); i++) {
    const double *a = r.cracks[i].seg();
    if (a[0] + a[2] < 0 && a[1] + a[3] < 0) left_below++;
    for (size_t j = 0; j < i; j++) EXPECT_GE(segment_distance_2d(a, r.cracks[j].seg()), 0.6);
  }
  EXPECT_GT(left_below, 0);
}

TEST(Population, ImpossibleRequestReportsError)
{
  // below the packing bound (72 at this spacing), above what random placement reaches (30)
  PopulationSpec s = box_spec(60, 1);
  s.spacing = 2.0;
  s.max_attempts = 20000;
  ASSERT_GT(population_capacity(s), 60.0);
  auto r = place_population(s, {}, in_box, nothing);
  EXPECT_NE(r.error.find("placed"), std::string::npos);
  EXPECT_LT(r.cracks.size(), 60u);
  EXPECT_EQ(r.attempts, 20000);
}

// A request beyond the bounds fails before any attempt, naming the keyword.
TEST(Population, UnboundedRequestsRefusedAtOnce)
{
  struct Case {
    long count, attempts;
    double spacing;
    const char *word;
  };
  for (const Case &c : {Case{100000000, 0, 0.0, "count 100000000"}, Case{50, 2000000000, 0.0, "attempts 2000000000"},
                        Case{0, 0, 0.0, "count 0"}, Case{-3, 0, 0.0, "count -3"},
                        Case{100, 10, 0.0, "attempts 10"}, Case{10000, 0, 2.0, "count 10000 cannot fit"}}) {
    PopulationSpec s = box_spec(c.count, 1);
    s.max_attempts = c.attempts;
    s.spacing = c.spacing;
    auto r = place_population(s, {}, in_box, nothing);
    EXPECT_NE(r.error.find(c.word), std::string::npos) << r.error;
    EXPECT_EQ(r.attempts, 0) << c.word;
    EXPECT_TRUE(r.cracks.empty());
  }
  // non-finite values (1e400 reads as inf) are named too
  for (int k = 0; k < 3; k++) {
    PopulationSpec s = box_spec(5, 1);
    (k == 0 ? s.len_hi : k == 1 ? s.zhi : s.ang_hi) = std::numeric_limits<double>::infinity();
    const std::string err = place_population(s, {}, in_box, nothing).error;
    EXPECT_NE(err.find(k == 0 ? "length" : k == 1 ? "z" : "angle"), std::string::npos) << err;
    EXPECT_NE(err.find("not finite"), std::string::npos) << err;
  }
  // the largest count and attempts allowed are accepted (as far as the bounds go)
  PopulationSpec s = box_spec(POPULATION_MAX_COUNT, 1);
  s.max_attempts = POPULATION_MAX_ATTEMPTS;
  EXPECT_EQ(population_bounds_error(s), "");
}

// The capacity bounds every arrangement, not only random ones: a hand-built dense array of
// parallel segments (columns L + s apart, rows s apart, centres in the box) never exceeds it.
TEST(Population, CapacityBoundsADenseArray)
{
  for (double sp : {0.1, 0.5, 2.0})
    for (double len : {0.5, 1.0, 3.0}) {
      PopulationSpec s = box_spec(1, 1);
      s.len_lo = s.len_hi = len;
      s.spacing = sp;
      const long cols = static_cast<long>(std::floor(20.0 / (len + sp))) + 1;
      const long rows = static_cast<long>(std::floor(10.0 / sp)) + 1;
      EXPECT_LE(static_cast<double>(cols * rows), population_capacity(s)) << sp << " " << len;
      EXPECT_GT(static_cast<double>(cols * rows), 0.1 * population_capacity(s)) << sp << " " << len;
    }
  PopulationSpec s = box_spec(1, 1);
  EXPECT_TRUE(std::isinf(population_capacity(s)));    // no spacing: no area bound
}

// Long cracks that may not cross, far more than fit: the work cap ends the placement within
// seconds (the same count on every rank) with an error instead of running for hours.
TEST(Population, WorkCapEndsACrowdedRequest)
{
  PopulationSpec s = box_spec(POPULATION_MAX_COUNT, 1);
  s.len_lo = s.len_hi = 5.0;
  auto r = place_population(s, {}, in_box, nothing);
  EXPECT_NE(r.error.find("gave up after"), std::string::npos) << r.error;
  EXPECT_GE(r.checks, POPULATION_MAX_CHECKS);
  EXPECT_LT(r.checks, POPULATION_MAX_CHECKS + 100000);
  EXPECT_LT(r.attempts, POPULATION_MAX_ATTEMPTS);
  for (size_t i = 1; i < r.cracks.size(); i += 37)    // what was placed is still valid
    EXPECT_GT(segment_distance_2d(r.cracks[i].seg(), r.cracks[i - 1].seg()), 0.0);
}

TEST(Population, RegionArea)
{
  PopulationSpec s = box_spec(1, 1);
  s.box_lo[0] = -1; s.box_hi[0] = 1; s.box_lo[1] = -1; s.box_hi[1] = 1;
  auto disc = [](double x, double y, double) { return x * x + y * y <= 1.0; };
  EXPECT_NEAR(region_area_2d(s, disc, 0.0), std::acos(-1.0), 1e-3);
}

TEST(Population, SplitMixIsUniformish)
{
  SplitMix64 g(42);
  double sum = 0;
  for (int i = 0; i < 100000; i++) {
    const double u = g.uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    sum += u;
  }
  EXPECT_NEAR(sum / 100000, 0.5, 0.005);
}

// Cracks that may cross: every attempt succeeds, and only the number of checks (which grows with
// the square of the count) stops the placement. The message used to call that "too crowded".
TEST(Population, WorkCapWithEveryAttemptPlacedSaysSo)
{
  PopulationSpec s = box_spec(POPULATION_MAX_COUNT, 1);
  s.len_lo = s.len_hi = 5.0;
  s.allow_crossing = true;
  auto r = place_population(s, {}, in_box, nothing);
  ASSERT_NE(r.error.find("gave up after"), std::string::npos) << r.error;
  EXPECT_EQ(static_cast<long>(r.cracks.size()), r.attempts);
  EXPECT_NE(r.error.find("every attempt succeeded"), std::string::npos) << r.error;
  EXPECT_EQ(r.error.find("too crowded"), std::string::npos) << r.error;
}
