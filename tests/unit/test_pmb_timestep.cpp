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

TEST(PmbTimestep, OneSpringMatchesTheHarmonicOscillator)
{
  // a single bond of stiffness k on a point of density rho: omega^2 = k / rho, and velocity
  // Verlet is stable for dt < 2 / omega = sqrt(4 rho / k); Silling-Askari's bound is the
  // factor-2-safer sqrt(2 rho / k)
  const double c = 3.0e20, v = 1e-9, r0 = 1e-3, rho = 8000.0;
  const double k = pmb_bond_stiffness(c, v, r0, 3.0e-3, 1e-3);
  EXPECT_DOUBLE_EQ(k, c * v / r0);
  EXPECT_NEAR(critical_timestep(rho, k), std::sqrt(2.0 * rho / k), 1e-25);
  EXPECT_NEAR(critical_timestep(rho, k) * std::sqrt(2.0), 2.0 / std::sqrt(k / rho), 1e-22);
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
