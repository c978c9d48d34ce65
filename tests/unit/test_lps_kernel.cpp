// The LPS kernels of pair_style peri/lps/fast against peri/lps's arithmetic as the host writes it
// (each expression spelled out here, in the host's order): every slot bit for bit, on rows with
// bonds near the horizon, compressed and stretched bonds, an atom without weighted volume and a
// row length that is not a multiple of the vector width.
#include "fastpair/lps_kernel.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

using namespace pericrack::fastpair;

namespace {

struct Body {
  std::vector<double> x, vfrac, theta, m;
  std::vector<int> type;
};

// atom 0 and n partners around it within a horizon of 3 spacings, displaced at random
Body body(int n, std::mt19937 &rng, double lc)
{
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Body b;
  b.x = {0.0, 0.0, 0.0};
  for (int k = 0; k < n; k++) {
    double p[3];
    do {
      for (double &c : p) c = 3.0 * lc * u(rng);
    } while (std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]) < 0.5 * lc);
    for (double c : p) b.x.push_back(c);
  }
  for (int k = 0; k <= n; k++) {
    b.vfrac.push_back(lc * lc * lc * (1.0 + 0.2 * u(rng)));
    b.type.push_back(1 + (k % 2));
    b.theta.push_back(1e-3 * u(rng));
    b.m.push_back(k == 3 ? 0.0 : 5.0 * std::pow(lc, 5) * (1.0 + 0.1 * u(rng)));    // atom 3: no m
  }
  return b;
}

}    // namespace

TEST(LpsKernel, EachSlotIsPeriLpsArithmeticBitForBit)
{
  const double lc = 1e-3, half_lc = 0.5 * lc, NEAR_ZERO = 2.2204e-16;
  const double delta_of_type[3] = {0.0, 3.015e-3, 2.6e-3};    // i (type 1) with types 1 and 2
  const double K = 1.59e11, G = 7.35e10;
  // bond vectors gathered (lps_bond_vectors) or given; several types and volumes, or one of each
  const double s00_of_type[3] = {0.0, 2e-3, 3e-3}, alpha_of_type[3] = {0.0, 0.25, 0.5};
  int broken = 0, kept = 0;
  for (const bool gather : {true, false})
    for (const bool uniform : {false, true})
      for (const bool smin_rule : {false, true}) {
      std::mt19937 rng(7);
      std::uniform_real_distribution<double> u(-1.0, 1.0);
      for (int n : {1, 7, 8, 13, 121}) {
        Body b = body(n, rng, lc);
        if (uniform)
          for (int k = 0; k <= n; k++) {
            b.vfrac[k] = b.vfrac[0];
            b.type[k] = 1;
          }
        std::vector<int> j(n);
        std::vector<double> r0(n), omega(n), dx(n), dy(n), dz(n);
        for (int s = 0; s < n; s++) {
          j[s] = s + 1;
          const double *p = &b.x[3 * j[s]];
          const double len = std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
          r0[s] = len * (1.0 + 2e-3 * u(rng));    // stretched or compressed
          omega[s] = 1.0 / len;
          for (int c = 0; c < 3; c++) (c == 0 ? dx : c == 1 ? dy : dz)[s] = b.x[c] - p[c];
        }
        r0[0] = std::sqrt(b.x[3] * b.x[3] + b.x[4] * b.x[4] + b.x[5] * b.x[5]);    // e below NEAR_ZERO
        // the padding slots of a row: the atom itself, r0 1
        const int np = (n + LPS_ROW_PAD - 1) / LPS_ROW_PAD * LPS_ROW_PAD;
        j.resize(np, 0);
        r0.resize(np, 1.0);
        omega.resize(np, 0.0);
        for (std::vector<double> *v : {&dx, &dy, &dz}) v->resize(np, 0.0);
        LpsRow row;
        row.n = np;
        row.j = j.data();
        std::vector<double> gx(np), gy(np), gz(np);
        lps_bond_vectors(np, j.data(), b.x.data(), b.x.data(), gx.data(), gy.data(), gz.data());
        row.dx = gather ? gx.data() : dx.data();
        row.dy = gather ? gy.data() : dy.data();
        row.dz = gather ? gz.data() : dz.data();
        row.r0 = r0.data();
        row.omega = omega.data();
        row.vfrac = uniform ? nullptr : b.vfrac.data();
        row.delta_of_type = uniform ? nullptr : delta_of_type;
        row.type = uniform ? nullptr : b.type.data();
        row.uniform = uniform;
        row.vfrac1 = b.vfrac[0];
        row.delta1 = delta_of_type[1];
        row.theta = b.theta.data();
        row.m = b.m.data();
        row.half_lc = half_lc;
        row.theta_i = b.theta[0];
        row.m_i = b.m[0];
        row.bulk = K;
        row.shear = G;
        // the breaking state: a smallest stretch or a critical stretch per atom, near the bonds'
        std::vector<double> state(n + 1);
        for (double &v : state) v = smin_rule ? 1e-3 * u(rng) : 1e-3 * (1.0 + u(rng));
        row.smin_rule = smin_rule;
        row.state = state.data();
        row.state_i = state[0];
        row.s00_of_type = uniform ? nullptr : s00_of_type;
        row.alpha_of_type = uniform ? nullptr : alpha_of_type;
        row.s00_1 = s00_of_type[1];
        row.alpha_1 = alpha_of_type[1];
        std::vector<double> term(np), fb(np), st(np), e(np), lam(np), cand(np);
        std::vector<unsigned char> brk(np);
        lps_dilatation_terms(row, term.data());
        lps_force_terms(row, fb.data(), st.data(), e.data(), lam.data(), brk.data(), cand.data());
        int near_horizon = 0;
        for (int s = 0; s < n; s++) {
          const int jj = j[s];
          // peri/lps (pair_peri_lps.cpp, compute; pair_peri.cpp, compute_dilatation), as written there
          const double delx = b.x[0] - b.x[3 * jj], dely = b.x[1] - b.x[3 * jj + 1], delz = b.x[2] - b.x[3 * jj + 2];
          const double r = sqrt(delx * delx + dely * dely + delz * delz);
          double dr = r - r0[s];
          if (fabs(dr) < NEAR_ZERO) dr = 0.0;
          const double delta = delta_of_type[b.type[jj]];
          double vfrac_scale = 1.0;
          if ((fabs(r0[s] - delta)) <= half_lc) {
            vfrac_scale = (-1.0 / (2 * half_lc)) * (r0[s]) + (1.0 + ((delta - half_lc) / (2 * half_lc)));
            near_horizon++;
          }
          const double om = omega[s];
          const double theta_term = om * r0[s] * dr * b.vfrac[jj] * vfrac_scale;
          double rk;
          if ((b.m[0] > 0.0) && (b.m[jj] > 0.0)) {
            rk = ((3.0 * K) - (5.0 * G)) * b.vfrac[jj] * vfrac_scale *
                ((om * b.theta[0] / b.m[0]) + (om * b.theta[jj] / b.m[jj])) * r0[s];
            rk += 15.0 * (G * b.vfrac[jj] * vfrac_scale) * ((om / b.m[0]) + (om / b.m[jj])) * dr;
          } else
            rk = 0.0;
          const double fbond = r > 0.0 ? -(rk / r) : 0.0;
          const std::string at = "gather " + std::to_string(gather) + " uniform " + std::to_string(uniform) +
              " n " + std::to_string(n) + " slot " + std::to_string(s);
          EXPECT_EQ(term[s], theta_term) << at;
          EXPECT_EQ(fb[s], fbond) << at;
          EXPECT_EQ(st[s], dr / r0[s]) << at;
          EXPECT_EQ(e[s], dr) << at;
          EXPECT_EQ(lam[s], vfrac_scale) << at;
          const double stretch = dr / r0[s];
          const double s00 = s00_of_type[b.type[jj]], alpha = alpha_of_type[b.type[jj]];
          const bool breaks = smin_rule ? stretch > s00 - alpha * std::max(state[0], state[jj])
                                        : stretch > std::min(state[0], state[jj]);
          EXPECT_EQ(brk[s] != 0, breaks) << at;
          EXPECT_EQ(cand[s], s00 - (alpha * stretch)) << at;
          (breaks ? broken : kept)++;
          EXPECT_TRUE(gx[s] == delx && gy[s] == dely && gz[s] == delz) << at;
          if (s == 0) EXPECT_EQ(e[s], 0.0);
          if (jj == 3) EXPECT_EQ(fb[s], 0.0);    // no weighted volume: no force
        }
        if (n == 121) EXPECT_GT(near_horizon, 0);
      }
    }
  EXPECT_GT(broken, 20);    // both outcomes are there
  EXPECT_GT(kept, 20);
}
