#include "geometry/pmb_timestep.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace pericrack;

TEST(PmbTimestep, HorizonScaleIsOneInsideAndFallsLinearlyToZero)
{
  const double half_lc = 0.5, delta = 3.0;
  EXPECT_DOUBLE_EQ(pmb_horizon_scale(1.0, delta, half_lc), 1.0);
  EXPECT_DOUBLE_EQ(pmb_horizon_scale(2.49, delta, half_lc), 1.0);
  EXPECT_DOUBLE_EQ(pmb_horizon_scale(2.5, delta, half_lc), 1.0);     // start of the ramp
  EXPECT_DOUBLE_EQ(pmb_horizon_scale(3.0, delta, half_lc), 0.5);     // bond ending on the horizon
  EXPECT_DOUBLE_EQ(pmb_horizon_scale(3.5, delta, half_lc), 0.0);     // end of the ramp
  EXPECT_NEAR(pmb_horizon_scale(2.75, delta, half_lc), 0.75, 1e-15);
}

namespace {
// Two free PMB points of density rho and volume v joined by one bond of rest length r0 (inside the
// horizon), integrated with velocity Verlet straight from the PMB force law: each end feels the
// force density c s v of the other along the bond, s = stretch. Starting stretched by u0 at rest,
// does |stretch| stay within twice its start over n steps?
bool two_points_stay_bounded(double c, double v, double r0, double rho, double dt, int n)
{
  const double u0 = 1e-6 * r0;
  double x[2] = {0.0, r0 + u0}, vel[2] = {0.0, 0.0}, a[2];
  auto accel = [&]() {
    const double s = (std::fabs(x[1] - x[0]) - r0) / r0;
    const double dir = x[1] > x[0] ? 1.0 : -1.0;    // unit vector from point 0 to point 1
    a[0] = c * s * v * dir / rho;
    a[1] = -a[0];
  };
  accel();
  for (int k = 0; k < n; k++) {
    for (int p = 0; p < 2; p++) {
      vel[p] += 0.5 * dt * a[p];
      x[p] += dt * vel[p];
    }
    accel();
    for (int p = 0; p < 2; p++) vel[p] += 0.5 * dt * a[p];
    if (!(std::fabs(std::fabs(x[1] - x[0]) - r0) < 2.0 * u0)) return false;
  }
  return true;
}
}    // namespace

TEST(PmbTimestep, TwoPointSpringGoesUnstableAtTheSillingAskariStep)
{
  // The bound is independent of this integration: two free points moving against each other are
  // the worst case of Silling-Askari's analysis, so velocity Verlet on them turns unstable exactly
  // at sqrt(2 rho / k). The edge is found by bisection on the integrated motion (on the stable side
  // Verlet keeps this start's amplitude exactly; past it the amplitude grows like cosh).
  const double c = 3.0e20, v = 1e-9, r0 = 1e-3, rho = 8000.0;
  const double bound = critical_timestep(rho, pmb_bond_stiffness(c, v, r0, 3.0e-3, 1e-3));
  double lo = 0.5 * bound, hi = 2.0 * bound;
  ASSERT_TRUE(two_points_stay_bounded(c, v, r0, rho, lo, 20000));
  ASSERT_FALSE(two_points_stay_bounded(c, v, r0, rho, hi, 20000));
  for (int it = 0; it < 40; it++) {
    const double mid = 0.5 * (lo + hi);
    (two_points_stay_bounded(c, v, r0, rho, mid, 20000) ? lo : hi) = mid;
  }
  EXPECT_NEAR(lo / bound, 1.0, 1e-5);
}

TEST(PmbTimestep, SimpleCubicFamilySumScalesWithSpacing)
{
  // Brute-force family of a simple-cubic interior point, horizon 3.015 a: stiffness ~ a^-2 for
  // c ~ delta^-4 and V = a^3, so dt_crit is proportional to a
  auto dt_of = [](double a) {
    const double delta = 3.015 * a, c = 12.0 * 191e9 / (M_PI * std::pow(delta, 4));
    double k = 0.0;
    int n = 0;
    for (int i = -4; i <= 4; i++)
      for (int j = -4; j <= 4; j++)
        for (int l = -4; l <= 4; l++) {
          const double r = a * std::sqrt(double(i * i + j * j + l * l));
          if (r > 0.0 && r <= delta) {
            k += pmb_bond_stiffness(c, a * a * a, r, delta, a);
            n++;
          }
        }
    EXPECT_EQ(n, 122);
    return critical_timestep(8000.0, k);
  };
  EXPECT_NEAR(dt_of(2e-3) / dt_of(1e-3), 2.0, 1e-12);
}

TEST(PmbTimestep, NoBondsMeansNoLimit)
{
  EXPECT_TRUE(std::isinf(critical_timestep(8000.0, 0.0)));
}
