#include "geometry/pmb_energy.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace pericrack;

TEST(PmbEnergy, HalfBondIsAQuarterOfCS2XiLambdaVj)
{
  const double c = 3.0e20, vj = 8e-9, r0 = 2e-3, delta = 6.03e-3, half_lc = 1e-3;
  const double s = 0.004, r = r0 * (1.0 + s);
  EXPECT_NEAR(pmb_half_bond_energy_density(c, vj, r, r0, delta, half_lc) / (0.25 * c * s * s * r0 * vj),
              1.0, 1e-12);
  // compression stores energy too; a bond near the horizon only its partial volume
  EXPECT_NEAR(pmb_half_bond_energy_density(c, vj, r0 * (1 - s), r0, delta, half_lc) /
                  (0.25 * c * s * s * r0 * vj), 1.0, 1e-12);
  const double r0h = 6.0e-3, lam = pmb_horizon_scale(r0h, delta, half_lc);
  EXPECT_GT(lam, 0.0);
  EXPECT_LT(lam, 1.0);
  EXPECT_NEAR(pmb_half_bond_energy_density(c, vj, r0h * (1 + s), r0h, delta, half_lc) /
                  (0.25 * c * s * s * r0h * lam * vj), 1.0, 1e-12);
  // peri/pmb's round-off guard: below 2.2204e-16 of extension there is no energy
  EXPECT_EQ(pmb_half_bond_energy_density(c, vj, r0 + 1e-16, r0, delta, half_lc), 0.0);
}

TEST(PmbEnergy, G0FromMicromodulusAndFromBulkModulusAgree)
{
  // PMB: c = 18 K / (pi delta^4); then pi c s0^2 delta^5 / 10 = 9 K delta s0^2 / 5
  const double K = 127.3e9, delta = 3.015e-3, s0 = 0.01;
  const double c = 18.0 * K / (M_PI * std::pow(delta, 4));
  EXPECT_NEAR(pmb_g0(c, s0, delta) / pmb_g0_from_bulk(K, s0, delta), 1.0, 1e-14);
  EXPECT_NEAR(pmb_g0_from_bulk(K, s0, delta), 1.8 * K * delta * s0 * s0, 1e-6);
}
