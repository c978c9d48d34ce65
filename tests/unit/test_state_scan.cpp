#include <gtest/gtest.h>

#include "guard/state_scan.h"

#include <cfloat>
#include <cmath>
#include <limits>
#include <vector>

using pericrack::scan_state;

namespace {

// n atoms at rest with finite positions and forces, all in group bit 1
struct State {
  std::vector<double> x, v, f;
  std::vector<int> mask;
  explicit State(int n) : x(3 * n), v(3 * n, 0.0), f(3 * n), mask(n, 1)
  {
    for (int k = 0; k < 3 * n; k++) {
      x[k] = 1e-3 * k - 0.05;
      f[k] = (k % 2 ? -1.0 : 1.0) * 1e12 * (k + 1);
    }
  }
  pericrack::StateScan scan(int groupbit = 1) const
  {
    return scan_state(x.data(), v.data(), f.data(), mask.data(), groupbit, static_cast<int>(mask.size()));
  }
};

}    // namespace

TEST(StateScan, FiniteExtremesAreFinite)
{
  State s(7);
  s.x[0] = DBL_MAX;
  s.x[1] = -DBL_MAX;
  s.v[4] = DBL_MIN / 8.0;    // subnormal
  s.f[20] = -0.0;
  EXPECT_TRUE(s.scan().finite);
  EXPECT_TRUE(State(0).scan().finite);
  EXPECT_EQ(State(0).scan().v2max, 0.0);
}

// every component of every array at every atom (sizes around the vector widths), NaN and both infinities
TEST(StateScan, AnyNonFiniteComponentIsFound)
{
  const double bad[] = {std::numeric_limits<double>::quiet_NaN(), -std::numeric_limits<double>::quiet_NaN(),
                        std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()};
  for (int n = 1; n <= 11; n++)
    for (int which = 0; which < 3; which++)
      for (int k = 0; k < 3 * n; k++)
        for (const double b : bad) {
          State s(n);
          std::vector<double> &a = which == 0 ? s.x : which == 1 ? s.v : s.f;
          a[k] = b;
          s.mask.assign(n, 0);    // outside the group too: the flag is over all atoms
          EXPECT_FALSE(s.scan().finite) << "n " << n << " array " << which << " component " << k;
        }
}

TEST(StateScan, LargestSpeedOfTheGroupOnly)
{
  State s(9);
  // speeds 5 (3-4-0), 13 (0-5-12) and 2 in the group; 100 outside it
  s.v[3 * 2 + 0] = 3.0, s.v[3 * 2 + 1] = -4.0;
  s.v[3 * 6 + 1] = 5.0, s.v[3 * 6 + 2] = 12.0;
  s.v[3 * 8 + 2] = -2.0;
  s.v[3 * 4 + 0] = 100.0;
  s.mask[4] = 2;
  const pericrack::StateScan r = s.scan();
  EXPECT_TRUE(r.finite);
  EXPECT_EQ(r.v2max, 169.0);
  EXPECT_EQ(s.scan(2).v2max, 10000.0);    // the other group: only atom 4
  EXPECT_EQ(s.scan(4).v2max, 0.0);        // an empty group
}

// finite components whose squared speed overflows: infinite, so that a speed limit catches it
TEST(StateScan, OverflowingSpeedIsInfinite)
{
  State s(3);
  s.v[4] = 1e200;
  const pericrack::StateScan r = s.scan();
  EXPECT_TRUE(r.finite);
  EXPECT_TRUE(std::isinf(r.v2max));
}
