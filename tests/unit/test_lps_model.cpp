// The LPS model's functions (src-plugin/lps/lps.h) against analytic values: the weighted volume and
// the dilatation of a homogeneous deformation (theta = 3 x the stretch, whatever the family), the
// energy density of a pure dilatation (K theta^2 / 2) and of a pure shear, the continuum moduli, the
// stable-step stiffness at Poisson's ratio 1/4 against PMB's.
#include "lps/lps.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

using namespace pericrack;

namespace {
struct Family {
  std::vector<double> x, y, z;    // reference bond vectors
};
// the simple-cubic family within delta (lattice spacing 1)
Family cubic_family(double m, bool half_space = false)
{
  Family f;
  const int n = static_cast<int>(m) + 1;
  for (int i = -n; i <= n; i++)
    for (int j = -n; j <= n; j++)
      for (int k = -n; k <= n; k++) {
        const double r2 = i * i + j * j + k * k;
        if (r2 == 0 || r2 > m * m + 1e-12) continue;
        if (half_space && i > 0) continue;
        f.x.push_back(i);
        f.y.push_back(j);
        f.z.push_back(k);
      }
  return f;
}
}    // namespace

TEST(LpsModel, InfluenceAndWeightedVolumeTerm)
{
  EXPECT_DOUBLE_EQ(lps::influence(2.0), 0.5);
  // inside the horizon lambda = 1: omega |xi|^2 V = |xi| V
  EXPECT_NEAR(lps::weighted_volume_term(4.0, 2.0, 3.0, 3.015, 0.5), 6.0, 1e-14);
  // at the horizon itself lambda = 1/2
  EXPECT_NEAR(lps::weighted_volume_term(3.015 * 3.015, 3.015, 1.0, 3.015, 0.5), 0.5 * 3.015, 1e-14);
}

TEST(LpsModel, HomogeneousStretchGivesThreeTimesItAsDilatation)
{
  // u = eps x: every bond extends by eps |xi|, theta = 3 eps for an interior family and for a
  // family cut in half (a free surface), because m is summed over the same bonds
  const double eps = 1e-3, delta = 3.015, half_lc = 0.5;
  for (bool half : {false, true}) {
    const Family f = cubic_family(delta, half);
    double m = 0.0, sum = 0.0;
    for (size_t b = 0; b < f.x.size(); b++) {
      const double rsq = f.x[b] * f.x[b] + f.y[b] * f.y[b] + f.z[b] * f.z[b], r0 = std::sqrt(rsq);
      const double lam = pmb::horizon_scale(r0, delta, half_lc);
      m += lps::weighted_volume_term(rsq, r0, 1.0, delta, half_lc);
      sum += lps::dilatation_term(lps::influence(r0), r0, eps * r0, 1.0, lam);
    }
    EXPECT_NEAR(lps::dilatation(sum, m), 3 * eps, 1e-15) << half;
  }
  EXPECT_EQ(lps::dilatation(0.0, 0.0), 0.0);    // a point without bonds
}

TEST(LpsModel, EnergyOfPureDilatationAndPureShear)
{
  const double K = 1.6e11, G = 7.3e10, delta = 3.015, half_lc = 0.5, eps = 1e-3;
  const Family f = cubic_family(delta);
  double m = 0.0;
  for (size_t b = 0; b < f.x.size(); b++) {
    const double rsq = f.x[b] * f.x[b] + f.y[b] * f.y[b] + f.z[b] * f.z[b];
    m += lps::weighted_volume_term(rsq, std::sqrt(rsq), 1.0, delta, half_lc);
  }
  // isotropic stretch: no deviatoric extension, W = K theta^2 / 2
  const double theta = 3 * eps;
  double dev = 0.0;
  for (size_t b = 0; b < f.x.size(); b++) {
    const double r0 = std::sqrt(f.x[b] * f.x[b] + f.y[b] * f.y[b] + f.z[b] * f.z[b]);
    const double ed = lps::deviatoric_extension(eps * r0, theta, r0);
    dev += lps::deviatoric_energy_term(G, m, lps::influence(r0), ed, 1.0, pmb::horizon_scale(r0, delta, half_lc));
  }
  EXPECT_NEAR(dev, 0.0, 1e-30 * G);
  EXPECT_DOUBLE_EQ(lps::volumetric_energy(K, theta), 0.5 * K * theta * theta);
  // small pure shear u_x = gamma y: theta = 0 to first order and e = gamma |xi| n_x n_y, so
  // sum omega e^2 V = gamma^2 sum |xi| (n_x n_y)^2 V -> m gamma^2 / 15 in the continuum (the mean
  // of (n_x n_y)^2 over the sphere is 1/15): W = G gamma^2 / 2, the classical shear energy. A
  // lattice family approaches it as the horizon grows (6 % above it at 3.015 spacings, 0.1 % at 15).
  const double gamma = 1e-4;
  const Family big = cubic_family(15.015);
  {
    double mb = 0.0, s = 0.0, w = 0.0;
    for (size_t b = 0; b < big.x.size(); b++) {
      const double x = big.x[b], y = big.y[b], z = big.z[b], rsq = x * x + y * y + z * z;
      mb += lps::weighted_volume_term(rsq, std::sqrt(rsq), 1.0, 15.015, half_lc);
    }
    auto ext = [&](size_t b, double &r0, double &lam) {
      const double x = big.x[b], y = big.y[b], z = big.z[b];
      r0 = std::sqrt(x * x + y * y + z * z);
      lam = pmb::horizon_scale(r0, 15.015, half_lc);
      return std::sqrt((x + gamma * y) * (x + gamma * y) + y * y + z * z) - r0;
    };
    double r0, lam;
    for (size_t b = 0; b < big.x.size(); b++) {
      const double e = ext(b, r0, lam);
      s += lps::dilatation_term(lps::influence(r0), r0, e, 1.0, lam);
    }
    const double th = lps::dilatation(s, mb);
    for (size_t b = 0; b < big.x.size(); b++) {
      const double e = ext(b, r0, lam);
      w += lps::deviatoric_energy_term(G, mb, lps::influence(r0), lps::deviatoric_extension(e, th, r0), 1.0, lam);
    }
    EXPECT_LT(std::fabs(th), gamma * gamma);    // second order only
    EXPECT_NEAR(w, 0.5 * G * gamma * gamma, 0.005 * 0.5 * G * gamma * gamma);
  }
  EXPECT_DOUBLE_EQ(lps::host_tally_deviatoric_term(G, m, 1.0, 2.0, 3.0, 1.0),
                   0.5 * lps::deviatoric_energy_term(G, m, 1.0, 2.0, 3.0, 1.0));
}

TEST(LpsModel, ContinuumModuli)
{
  const double E = 191e9;
  EXPECT_NEAR(lps::bulk_modulus(E, 0.25), E / 1.5, 1e-3);
  EXPECT_NEAR(lps::shear_modulus(E, 0.25), E / 2.5, 1e-3);
  // E = 9 K G / (3 K + G) for any nu
  for (double nu : {0.1, 0.25, 0.3, 0.45}) {
    const double K = lps::bulk_modulus(E, nu), G = lps::shear_modulus(E, nu);
    EXPECT_NEAR(9 * K * G / (3 * K + G), E, 1e-6 * E);
  }
  EXPECT_NEAR(lps::dilatation_modulus(lps::bulk_modulus(E, 0.25), lps::shear_modulus(E, 0.25)), 0.0, 1e-4);
  EXPECT_NEAR(lps::continuum_weighted_volume(2.0), 16 * M_PI, 1e-12);
}

TEST(LpsModel, StableStepStiffnessIsPmbsAtQuarterPoisson)
{
  // at nu = 1/4 the spring part with the continuum m = pi delta^4 is PMB's micromodulus function:
  // 15 G omega (2 / m) = 18 K / (pi delta^4) / |xi|
  const double E = 191e9, delta = 6e-3, r0 = 2e-3;
  const double K = lps::bulk_modulus(E, 0.25), G = lps::shear_modulus(E, 0.25);
  const double m = lps::continuum_weighted_volume(delta);
  const double lps_k = lps::spring_stiffness(G, m, m, lps::influence(r0), 1.0, 1.0);
  const double pmb_k = pmb::bond_stiffness(pmb::micromodulus(E, delta), 1.0, r0, 2 * delta, 1e-3);
  EXPECT_NEAR(lps_k, pmb_k, 1e-9 * pmb_k);
  // a partner's share of the coupling, 3 omega r0 V lambda g_j / m_j: with omega r0 = 1 it is
  // 3 V lambda g_j / m_j; a partner without a family (m_j = 0) couples nothing
  EXPECT_NEAR(lps::partner_coupling(0.5, 2.0, 1.5, 0.5, 2.0, 3.0), 1.5, 1e-15);
  EXPECT_EQ(lps::partner_coupling(0.5, 2.0, 1.0, 1.0, 2.0, 0.0), 0.0);
  EXPECT_EQ(lps::spring_stiffness(G, 0.0, 0.0, 1.0, 1.0, 1.0), 0.0);
}

TEST(LpsModel, CriticalStretchRelationAgainstQuadratureOfItsState)
{
  // the state of the relation evaluated by a midpoint rule: bonds xi with xi_z > 0 cross the plane
  // z = 0 from the points at heights -xi_z < z < 0; per unit area the pairwise energy is
  // int xi_z (15 G / m) omega (s0 |xi|)^2 dxi, and the points at depth d have the dilatation
  // 3 s0 / m int_{xi_z > d} |xi| dxi, with the energy (K - 5G/3) theta^2 / 2 on both sides.
  const double E = 191e9, delta = 3e-3, s0 = 0.01;
  for (double nu : {0.2, 0.25, 0.3}) {
    const double K = lps::bulk_modulus(E, nu), G = lps::shear_modulus(E, nu);
    const double m = lps::continuum_weighted_volume(delta);
    const int n = 120;
    const double h = 2 * delta / n;
    double pair = 0.0;
    std::vector<double> cap(n / 2, 0.0);    // int_{xi_z > depth} |xi|, depth at the bins' centres
    for (int a = 0; a < n; a++)
      for (int b = 0; b < n; b++)
        for (int c = n / 2; c < n; c++) {
          const double x = -delta + h * (a + 0.5), y = -delta + h * (b + 0.5), z = -delta + h * (c + 0.5);
          const double r = std::sqrt(x * x + y * y + z * z);
          if (r >= delta) continue;
          pair += z * 15 * G / m * (1 / r) * (s0 * r) * (s0 * r) * h * h * h;
          for (int k = 0; k < n / 2; k++)
            if (z > h * (k + 0.5)) cap[k] += r * h * h * h;
        }
    double dil = 0.0;
    for (int k = 0; k < n / 2; k++) {
      const double theta = 3 * s0 / m * cap[k];
      dil += 2 * 0.5 * (K - 5 * G / 3) * theta * theta * h;
    }
    EXPECT_NEAR(pair, 3 * G * s0 * s0 * delta, 0.01 * 3 * G * s0 * s0 * delta) << nu;
    EXPECT_NEAR(pair + dil, lps::g0(s0, K, G, delta), 0.01 * lps::g0(s0, K, G, delta)) << nu;
    EXPECT_NEAR(lps::critical_stretch(lps::g0(s0, K, G, delta), K, G, delta), s0, 1e-15);
  }
  // nu = 1/4: PMB's relation, G0 = 9 K delta s0^2 / 5
  const double K = lps::bulk_modulus(E, 0.25), G = lps::shear_modulus(E, 0.25);
  EXPECT_NEAR(lps::g0(s0, K, G, delta), 9 * K * delta * s0 * s0 / 5, 1e-9 * K * delta * s0 * s0);
}
