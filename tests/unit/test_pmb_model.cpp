// The PMB model's functions (src-plugin/pmb/pmb.h) against analytic values and independent
// evaluations: the textbook bond (force density c V lambda s along the bond), the micropotential's
// energy, the two-point Verlet stability edge, closed forms of the wave speeds and the literature's
// tables, the breaking rules on hand-made cases.
#include "pmb/pmb.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

using namespace pericrack;

TEST(PmbBond, StretchAndForceOfAStretchedBond)
{
  // a bond of 3 mm stretched by 0.5 %: force density c V lambda s, pulling the ends together
  const double r0 = 3e-3, s = 0.005, ks = 2.5e8;
  const pmb::Bond b = pmb::bond((r0 * (1 + s)) * (r0 * (1 + s)), r0, ks);
  EXPECT_NEAR(b.stretch, s, 1e-15);
  EXPECT_NEAR(b.dr, r0 * s, 1e-18);
  // the force on i is fbond * (x_i - x_j): attractive, magnitude ks * s
  EXPECT_LT(b.fbond, 0.0);
  EXPECT_NEAR(-b.fbond * b.r, ks * s, 1e-6 * ks * s);
  // compression pushes apart
  EXPECT_GT(pmb::bond((r0 * 0.99) * (r0 * 0.99), r0, ks).fbond, 0.0);
  // coincident points: no force (peri/pmb applies none), no division by zero
  EXPECT_EQ(pmb::bond(0.0, r0, ks).fbond, 0.0);
  // peri/pmb's round-off guard: an extension below 2.2204e-16 is none
  EXPECT_EQ(pmb::extension(r0 + 1e-16, r0), 0.0);
  EXPECT_NE(pmb::extension(r0 + 1e-15, r0), 0.0);
}

TEST(PmbBond, ContactReachNeverPassesOverAPairInContact)
{
  // peri/pmb's contact: r < min(0.9 r0, 1.35 lc), r and d in double as the pair computes them.
  // Pairs at the edge of contact (r within a few ulps of d) on both sides of the 1.35 lc switch:
  // every one in contact must be below the reach; and the reach (a float) is no looser than
  // 1.2e-7 (float's rounding, upwards) above d^2.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int inside = 0;
  for (int t = 0; t < 200000; t++) {
    const double lc = std::pow(10.0, -4.0 + 2.0 * u(rng));
    const double r0 = lc * (0.5 + 3.0 * u(rng));
    const double rsq0 = r0 * r0;
    const double d = std::min(0.9 * std::sqrt(rsq0), 1.35 * lc);
    double r = d * (1.0 + 4e-16 * (u(rng) - 0.5) * 8);
    if (t % 4 == 0) r = d * u(rng);
    const double rsq = r * r;
    const bool contact = std::sqrt(rsq) < d;
    if (contact) {
      inside++;
      EXPECT_LT(rsq, pmb::contact_reach_rsq(rsq0, lc)) << "r0 " << r0 << " lc " << lc << " r " << r;
    }
    EXPECT_LT(pmb::contact_reach_rsq(rsq0, lc), d * d * (1.0 + 1.2e-7));
  }
  EXPECT_GT(inside, 50000);
}

TEST(RayleighSpeed, PoissonSolidHasTheClosedForm)
{
  // nu = 1/4 (lambda = mu): c_R / c_s = sqrt(2 - 2 / sqrt(3)) (Rayleigh 1885)
  const double E = 191e9, rho = 8000.0, nu = 0.25;
  const double cs = std::sqrt(E / (2 * (1 + nu)) / rho);
  EXPECT_NEAR(pmb::rayleigh_speed(E, nu, rho) / cs, std::sqrt(2.0 - 2.0 / std::sqrt(3.0)), 1e-9);
  EXPECT_NEAR(pmb::rayleigh_speed(E, nu, rho), 2842.0, 2.0);
}

TEST(RayleighSpeed, TabulatedRatiosForOtherPoisson)
{
  // c_R / c_s from the literature's tables (e.g. Achenbach, Wave Propagation in Elastic Solids)
  const double nu[] = {0.0, 0.3}, ratio[] = {0.8740, 0.9274};
  for (int k = 0; k < 2; k++) {
    const double cs = std::sqrt(1.0 / (2 * (1 + nu[k])));
    EXPECT_NEAR(pmb::rayleigh_speed(1.0, nu[k], 1.0) / cs, ratio[k], 5e-4) << nu[k];
  }
}

TEST(PmbEnergy, HalfBondIsAQuarterOfCS2XiLambdaVj)
{
  const double c = 3.0e20, vj = 8e-9, r0 = 2e-3, delta = 6.03e-3, half_lc = 1e-3;
  const double s = 0.004;
  auto density = [&](double r, double r0_) {
    const pmb::Bond b = pmb::bond(r * r, r0_, c, vj, delta, half_lc);
    return pmb::half_bond_energy(b.rk, b.dr);
  };
  EXPECT_NEAR(density(r0 * (1.0 + s), r0) / (0.25 * c * s * s * r0 * vj), 1.0, 1e-12);
  // compression stores energy too; a bond near the horizon only its partial volume
  EXPECT_NEAR(density(r0 * (1 - s), r0) / (0.25 * c * s * s * r0 * vj), 1.0, 1e-12);
  const double r0h = 6.0e-3, lam = pmb::horizon_scale(r0h, delta, half_lc);
  EXPECT_GT(lam, 0.0);
  EXPECT_LT(lam, 1.0);
  EXPECT_NEAR(density(r0h * (1 + s), r0h) / (0.25 * c * s * s * r0h * lam * vj), 1.0, 1e-12);
  // peri/pmb's round-off guard: below 2.2204e-16 of extension there is no energy
  EXPECT_EQ(density(r0 + 1e-16, r0), 0.0);
}

TEST(PmbEnergy, ForceIsTheDerivativeOfTheBondEnergy)
{
  // the whole bond's energy per V_i is twice the half-bond density; its derivative with respect to
  // the bond length (central differences) is the force density rk = -fbond r
  const double c = 3.0e20, vj = 8e-9, r0 = 2.5e-3, delta = 3.015e-3, half_lc = 0.5e-3;
  for (const double s : {-0.01, 0.002, 0.007}) {
    const double r = r0 * (1 + s), h = 1e-9 * r0;
    auto w = [&](double rr) {
      const pmb::Bond b = pmb::bond(rr * rr, r0, c, vj, delta, half_lc);
      return 2.0 * pmb::half_bond_energy(b.rk, b.dr);
    };
    const pmb::Bond b = pmb::bond(r * r, r0, c, vj, delta, half_lc);
    EXPECT_NEAR((w(r + h) - w(r - h)) / (2 * h) / (-b.fbond * b.r), 1.0, 1e-6) << s;
  }
}

TEST(PmbEnergy, G0IsTheEnergyOfTheBondsAcrossAUnitArea)
{
  // Brute force: bonds of a continuum at the critical stretch s0 that cross a plane, each bond
  // carrying the energy w = c s0^2 |xi| / 2 per unit volume squared, integrated over the half-space
  // below the plane (depth z) and the bonds from there reaching above it (Silling and Askari 2005)
  const double c = 3.0e20, s0 = 0.01, delta = 3.0e-3;
  const int n = 400;
  double sum = 0.0;
  // G0 = int_0^delta dz int_{z}^{delta} 2 pi r^2 dr int_{cos theta > z / r} (w) sin theta dtheta
  //    = int_0^delta dz int_z^delta 2 pi r^2 (1 - z / r) w(r) dr
  for (int a = 0; a < n; a++) {
    const double z = (a + 0.5) * delta / n;
    for (int b = 0; b < n; b++) {
      const double r = z + (b + 0.5) * (delta - z) / n;
      const double w = 0.5 * c * s0 * s0 * r;
      sum += 2 * M_PI * r * r * (1 - z / r) * w * (delta / n) * ((delta - z) / n);
    }
  }
  EXPECT_NEAR(pmb::g0(c, s0, delta) / sum, 1.0, 2e-3);
}

TEST(PmbContinuum, BulkModulusIsThatOfTheMicropotentialUnderIsotropicStretch)
{
  // An interior point of a fine simple-cubic lattice under a uniform stretch s: its strain energy
  // density, the sum of its half-bond densities, equals (9/2) K s^2 of the continuum
  const double delta = 3.0e-3, a = delta / 24.0, c = 3.0e20, s = 1e-4;
  const int m = 25;
  double wsum = 0.0;
  for (int i = -m; i <= m; i++)
    for (int j = -m; j <= m; j++)
      for (int k = -m; k <= m; k++) {
        const double r0 = a * std::sqrt(double(i * i + j * j + k * k));
        if (r0 == 0.0 || r0 > delta + 0.5 * a) continue;
        const double r = r0 * (1 + s);
        const pmb::Bond b = pmb::bond(r * r, r0, c, a * a * a, delta, 0.5 * a);
        wsum += pmb::half_bond_energy(b.rk, b.dr);
      }
  EXPECT_NEAR(wsum / (4.5 * pmb::bulk_modulus(c, delta) * s * s), 1.0, 0.02);
  // nu = 1/4: E = 3 K (1 - 2 nu) = 1.5 K, and the deck's c = 12 E / (pi delta^4) inverts it
  EXPECT_NEAR(pmb::young_modulus(c, delta) / (1.5 * pmb::bulk_modulus(c, delta)), 1.0, 1e-14);
  EXPECT_NEAR(pmb::micromodulus(191e9, delta) * M_PI * std::pow(delta, 4) / 12.0 / 191e9, 1.0, 1e-14);
}

TEST(PmbContinuum, WaveSpeedsOfSteel)
{
  // E = 191 GPa, rho = 8000: bar speed 4886 m/s, shear speed sqrt(E / (2 (1 + nu)) / rho)
  EXPECT_NEAR(pmb::bar_speed(191e9, 8000.0), 4886.2, 0.1);
  EXPECT_NEAR(pmb::shear_speed(191e9, 0.25, 8000.0), std::sqrt(191e9 / 2.5 / 8000.0), 1e-9);
}

TEST(PmbBreaking, OlderHostsBreakAboveTheSmallerCriticalStretch)
{
  EXPECT_TRUE(pmb::breaks_min_s0(0.011, 0.010, 0.012));
  EXPECT_TRUE(pmb::breaks_min_s0(0.011, 0.012, 0.010));
  EXPECT_FALSE(pmb::breaks_min_s0(0.0099, 0.010, 0.012));
  EXPECT_FALSE(pmb::breaks_min_s0(0.010, 0.010, 0.010));    // at the threshold: holds
  EXPECT_FALSE(pmb::breaks_min_s0(-0.5, 0.010, 0.010));     // compression never breaks
}

TEST(PmbBreaking, NewerHostsLowerTheThresholdByTheLargerSmallestStretch)
{
  // s00 = 0.01, alpha = 0.25: an end whose bonds are all stretched by at least 0.004 lowers the
  // threshold to 0.009; a compressed end raises it
  EXPECT_TRUE(pmb::breaks_smin(0.0095, 0.01, 0.25, 0.004, -0.002));
  EXPECT_FALSE(pmb::breaks_smin(0.0085, 0.01, 0.25, 0.004, -0.002));
  EXPECT_FALSE(pmb::breaks_smin(0.0102, 0.01, 0.25, -0.002, -0.004));
  EXPECT_TRUE(pmb::breaks_smin(0.0101, 0.01, 0.0, 0.5, 0.5));    // alpha 0: s00 alone
}

TEST(PmbBreaking, ThresholdStatisticIsS00MinusAlphaTimesTheSmallestStretch)
{
  // the largest candidate over an atom's bonds is s00 - alpha (smallest stretch) for alpha >= 0
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-0.01, 0.02);
  for (int t = 0; t < 100; t++) {
    const double alpha = 0.5 * (t % 5), s00 = 0.01;
    double best = -INFINITY, smin = INFINITY;
    for (int k = 0; k < 30; k++) {
      const double s = u(rng);
      best = std::max(best, pmb::threshold_candidate(s00, alpha, s));
      smin = std::min(smin, s);
    }
    EXPECT_NEAR(best, s00 - alpha * smin, 1e-15);
  }
}

TEST(PmbContact, ContactRepelsWithFifteenTimesTheBondStiffness)
{
  // two points 10 % closer than their contact distance d: force density 15 c V_j |dr| / delta on i,
  // along x_i - x_j (apart)
  const double c = 3.0e20, vj = 1e-9, delta = 3.015e-3, lc = 1e-3, rsq0 = lc * lc;
  const double d = pmb::contact_distance(rsq0, lc);
  EXPECT_NEAR(d, 0.9e-3, 1e-18);
  EXPECT_NEAR(pmb::contact_distance(4 * rsq0, lc), 1.35e-3, 1e-18);    // bounded by 1.35 lc
  const double r = 0.9 * d, dr = r - d;
  const double rk = pmb::contact_force_density(pmb::contact_stiffness(c), vj, dr, delta);
  const double f = pmb::force_factor(rk, r) * r;    // along the unit vector x_i - x_j
  EXPECT_GT(f, 0.0);
  EXPECT_NEAR(f / (15 * c * vj * (0.1 * d) / delta), 1.0, 1e-12);
  EXPECT_GT(pmb::bond_energy(rk, dr), 0.0);
}
TEST(PmbTimestep, HorizonScaleIsOneInsideAndFallsLinearlyToZero)
{
  const double half_lc = 0.5, delta = 3.0;
  EXPECT_DOUBLE_EQ(pmb::horizon_scale(1.0, delta, half_lc), 1.0);
  EXPECT_DOUBLE_EQ(pmb::horizon_scale(2.49, delta, half_lc), 1.0);
  EXPECT_DOUBLE_EQ(pmb::horizon_scale(2.5, delta, half_lc), 1.0);     // start of the ramp
  EXPECT_DOUBLE_EQ(pmb::horizon_scale(3.0, delta, half_lc), 0.5);     // bond ending on the horizon
  EXPECT_DOUBLE_EQ(pmb::horizon_scale(3.5, delta, half_lc), 0.0);     // end of the ramp
  EXPECT_NEAR(pmb::horizon_scale(2.75, delta, half_lc), 0.75, 1e-15);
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
  const double bound = pmb::critical_timestep(rho, pmb::bond_stiffness(c, v, r0, 3.0e-3, 1e-3));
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
            k += pmb::bond_stiffness(c, a * a * a, r, delta, a);
            n++;
          }
        }
    EXPECT_EQ(n, 122);
    return pmb::critical_timestep(8000.0, k);
  };
  EXPECT_NEAR(dt_of(2e-3) / dt_of(1e-3), 2.0, 1e-12);
}

TEST(PmbTimestep, NoBondsMeansNoLimit)
{
  EXPECT_TRUE(std::isinf(pmb::critical_timestep(8000.0, 0.0)));
}
