// The fast pair's pure parts against independent evaluations: the PMB bond from its textbook
// definition (force density c V lambda s along the bond, s = (r - r0) / r0), the bond-cache and
// lattice-grid kernels against a brute-force long-double loop over the same synthetic bonds.
#include "fastpair/bond_cache.h"
#include "fastpair/cache_kernel.h"
#include "fastpair/grid_kernel.h"
#include "fastpair/grid_layout.h"
#include "pmb/pmb.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstring>
#include <random>
#include <set>
#include <vector>

using namespace pericrack;
using namespace pericrack::fastpair;

TEST(CacheKernel, UniformAndGeneralKernelsMatchTheTextbookBond)
{
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const int n = 37;    // not a multiple of any vector width
  const double lc = 1e-3, delta = 3.015e-3, c = 1.3e20, vf = 1e-9;
  std::vector<double> dx(n), dy(n), dz(n), r0(n), vfj(n, vf), kk(n, c), dl(n, delta);
  for (int k = 0; k < n; k++) {
    const double ax = u(rng), ay = u(rng), az = u(rng), len = (1.0 + 2.0 * std::fabs(u(rng))) * lc;
    const double nrm = std::sqrt(ax * ax + ay * ay + az * az);
    r0[k] = len;
    const double r = len * (1.0 + 0.004 * u(rng));
    dx[k] = r * ax / nrm;
    dy[k] = r * ay / nrm;
    dz[k] = r * az / nrm;
  }
  std::vector<double> fb(n), st(n), rk(n), dr(n), fi(n), fj(n), st2(n), dr2(n), rki(n), rkj(n);
  cache_bonds_uniform(n, dx.data(), dy.data(), dz.data(), r0.data(), c * vf, delta, 0.5 * lc, fb.data(),
                      st.data(), rk.data(), dr.data());
  CacheBonds b;
  b.n = n;
  b.dx = dx.data(), b.dy = dy.data(), b.dz = dz.data(), b.r0 = r0.data(), b.vfj = vfj.data();
  b.kk = kk.data(), b.delta = dl.data(), b.k1 = c, b.delta1 = delta, b.vfi = vf, b.half_lc = 0.5 * lc;
  b.stretch = st2.data(), b.dr = dr2.data(), b.rki = rki.data(), b.rkj = rkj.data(), b.fi = fi.data(), b.fj = fj.data();
  for (bool one : {true, false}) {
    cache_bonds(b, one);
    for (int k = 0; k < n; k++) {
      const long double r = std::sqrt((long double) dx[k] * dx[k] + (long double) dy[k] * dy[k] + (long double) dz[k] * dz[k]);
      const long double s = (r - r0[k]) / r0[k];
      // partial volume: 1 inside delta - lc/2, linear to 0 at delta + lc/2
      const long double lam = r0[k] <= delta - 0.5 * lc ? 1.0L : (delta + 0.5 * lc - r0[k]) / lc;
      const long double force = c * vf * lam * s;    // force density along the bond
      // double rounding of r (1e-16 relative) before the subtraction r - r0: the stretch is good to
      // a few 1e-16 absolute, as in peri/pmb itself
      EXPECT_NEAR(st[k], (double) s, 1e-15);
      EXPECT_NEAR(-fb[k] * (double) r, (double) force, c * vf * 1e-15);
      EXPECT_EQ(st2[k], st[k]);    // one bond arithmetic: both kernels agree bit for bit
      EXPECT_EQ(fi[k], fb[k]);
      EXPECT_EQ(fj[k], fb[k]);
    }
  }
}

namespace {

// A synthetic lattice grid: nx x ny x nz sites (z fastest), every bond within 3 spacings as a
// slot of random ownership, random displacements on top of a rigid shift.
struct Grid {
  int n[3] = {9, 8, 6};
  double lc = 1e-3;
  int gn = 0;
  std::vector<int> goff, ncls, dl;    // dl: 3 per direction (upper end relative to lower)
  std::vector<uint8_t> slot;
  std::vector<double> tab, xi, x, y, z, s0;
  double ks0 = 2.0e8;
  int tab_block = 0, tab_blocks = 1;    // r0 tables per block of sites (0: one per direction)

  int site(int i, int j, int k) const { return (i * n[1] + j) * n[2] + k; }
  // the r0 table of a bond in direction d whose lower end is site g
  const double *table(int d, int g) const
  {
    return &tab[2 * G_NCLS * (static_cast<size_t>(d) * tab_blocks + (tab_block ? g / tab_block : 0))];
  }

  // Tables per block of tb sites, each its own: in even blocks the direction's two classes in the
  // other order, in odd ones 38 other lengths first (more than the 32 of the permute registers),
  // and in each block the stiffness scaled by 1 + 0.05 block; the slots renumbered to match.
  void split_tables(int tb)
  {
    const int nd = static_cast<int>(goff.size());
    tab_block = tb;
    tab_blocks = (gn + tb - 1) / tb;
    std::vector<double> per(static_cast<size_t>(nd) * tab_blocks * 2 * G_NCLS, 1.0);
    ncls.assign(static_cast<size_t>(nd) * tab_blocks, 0);
    for (int d = 0; d < nd; d++)
      for (int b = 0; b < tab_blocks; b++) {
        const double *t0 = &tab[2 * G_NCLS * d];
        double *t = &per[2 * G_NCLS * (static_cast<size_t>(d) * tab_blocks + b)];
        const int first = b % 2 ? 38 : 0;
        for (int c = 0; c < first; c++) t[c] = t0[0] * (1.0 + 1e-3 * (c + 1)), t[G_NCLS + c] = -1.0;
        for (int c = 0; c < 2; c++) {
          const int k = b % 2 ? first + c : 1 - c;    // where class c of the direction goes
          t[k] = t0[c];
          t[G_NCLS + k] = t0[G_NCLS + c] * (1.0 + 0.05 * b);
        }
        ncls[static_cast<size_t>(d) * tab_blocks + b] = first + 2;
        for (int g = b * tb; g < std::min(gn, (b + 1) * tb); g++) {
          uint8_t &sl = slot[static_cast<size_t>(d) * gn + g];
          if (!(sl & (G_LO | G_HI))) continue;
          const int c = sl & G_CLS;
          sl = static_cast<uint8_t>((sl & (G_LO | G_HI)) | (b % 2 ? first + c : 1 - c));
        }
      }
    tab.swap(per);
  }

  Grid(unsigned seed, double strain, double shift, bool isotropic = false)
  {
    gn = n[0] * n[1] * n[2];
    for (int a = -3; a <= 3; a++)
      for (int b = -3; b <= 3; b++)
        for (int c = -3; c <= 3; c++) {
          const int o = (a * n[1] + b) * n[2] + c;
          if (a * a + b * b + c * c > 9 || o <= 0) continue;
          goff.push_back(o);
          dl.insert(dl.end(), {a, b, c});
        }
    const int nd = static_cast<int>(goff.size());
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    tab.assign(static_cast<size_t>(nd) * 2 * G_NCLS, 1.0);
    ncls.assign(nd, 2);
    slot.assign(static_cast<size_t>(nd) * gn + G_PAD, 0);
    for (int d = 0; d < nd; d++) {
      const double len = lc * std::sqrt(double(dl[3 * d] * dl[3 * d] + dl[3 * d + 1] * dl[3 * d + 1] + dl[3 * d + 2] * dl[3 * d + 2]));
      double *t = &tab[2 * G_NCLS * d];
      t[0] = len;
      t[1] = std::nextafter(len, 1.0);    // a second bit pattern of the same length
      t[G_NCLS] = ks0 * (1.0 + 0.1 * d / nd);
      t[G_NCLS + 1] = t[G_NCLS] * 0.5;
      for (int c = 0; c < 3; c++) xi.push_back(-dl[3 * d + c] * lc);
      for (int i = 0; i < n[0]; i++)
        for (int j = 0; j < n[1]; j++)
          for (int k = 0; k < n[2]; k++) {
            const int i2 = i + dl[3 * d], j2 = j + dl[3 * d + 1], k2 = k + dl[3 * d + 2];
            if (i2 < 0 || i2 >= n[0] || j2 < 0 || j2 >= n[1] || k2 < 0 || k2 >= n[2]) continue;
            const double p = 0.5 * (u(rng) + 1.0);
            const uint8_t own = p < 0.6 ? (G_LO | G_HI) : p < 0.75 ? G_LO : p < 0.9 ? G_HI : 0;
            if (own) slot[static_cast<size_t>(d) * gn + site(i, j, k)] = own | (p < 0.3 ? 1 : 0);
          }
    }
    for (auto *v : {&x, &y, &z, &s0}) v->assign(gn + G_PAD, 0.0);
    for (int i = 0; i < n[0]; i++)
      for (int j = 0; j < n[1]; j++)
        for (int k = 0; k < n[2]; k++) {
          const int g = site(i, j, k);
          const double p[3] = {i * lc, j * lc, k * lc};
          double *q[3] = {&x[g], &y[g], &z[g]};
          for (int c = 0; c < 3; c++) *q[c] = p[c] + shift + (isotropic ? strain * p[c] : strain * lc * u(rng));
          s0[g] = 2e-3 * (1.0 + 0.5 * u(rng));
        }
  }

  GridArgs args(std::vector<double> &f, std::vector<double> &smax, std::vector<float> &smin,
                std::vector<float> &hi, std::vector<float> &lo)
  {
    f.assign(3 * static_cast<size_t>(gn + G_PAD), 0.0);
    smax.assign(gn + G_PAD, -INFINITY);
    smin.assign(gn + G_PAD, INFINITY);
    hi.assign(gn + G_PAD, 0.0f);
    lo.assign(gn + G_PAD, 0.0f);
    for (int g = 0; g < gn; g++) split_threshold(s0[g], hi[g], lo[g]);
    GridArgs a;
    a.gn = gn;
    a.ndir = static_cast<int>(goff.size());
    a.goff = goff.data();
    a.ncls = ncls.data();
    a.slot = slot.data();
    a.tab = tab.data();
    a.tab_block = tab_block;
    a.tab_blocks = tab_blocks;
    a.x = x.data(), a.y = y.data(), a.z = z.data(), a.s0 = s0.data();
    a.fx = f.data(), a.fy = f.data() + (gn + G_PAD), a.fz = f.data() + 2 * (gn + G_PAD);
    a.smax = smax.data();
    a.smin = smin.data();
    a.xi_d = xi.data();
    a.thr_hi = hi.data(), a.thr_lo = lo.data();
    a.s00 = 0.0, a.alpha = 1.0;    // smax = -min stretch (the newer hosts' rule)
    return a;
  }
};

// brute force, long double: per site force, the sum of |bond force| (the scale of its rounding),
// the smallest stretch at each local end, and each bond's stretch and threshold
struct Reference {
  std::vector<long double> f[3], scale, smin;
  std::vector<long double> st, thr;    // per slot (d * gn + g); NaN where empty
  explicit Reference(const Grid &G)
  {
    const int gn = G.gn, nd = static_cast<int>(G.goff.size());
    for (auto &v : f) v.assign(gn, 0.0L);
    scale.assign(gn, 0.0L);
    smin.assign(gn, INFINITY);
    st.assign(static_cast<size_t>(nd) * gn, NAN);
    thr = st;
    for (int d = 0; d < nd; d++)
      for (int g = 0; g + G.goff[d] < gn; g++) {
        const uint8_t s = G.slot[static_cast<size_t>(d) * gn + g];
        if (!(s & (G_LO | G_HI))) continue;
        const int h = g + G.goff[d];
        const long double b[3] = {(long double) G.x[g] - G.x[h], (long double) G.y[g] - G.y[h], (long double) G.z[g] - G.z[h]};
        const long double r = std::sqrt(b[0] * b[0] + b[1] * b[1] + b[2] * b[2]);
        const double *t = G.table(d, g);
        const long double r0 = t[s & G_CLS], ks = t[G_NCLS + (s & G_CLS)];
        const long double stretch = (r - r0) / r0, fmag = ks * stretch;
        st[static_cast<size_t>(d) * gn + g] = stretch;
        thr[static_cast<size_t>(d) * gn + g] = std::min(G.s0[g], G.s0[h]);
        for (int c = 0; c < 3; c++) {
          const long double fc = -fmag * b[c] / r;
          if (s & G_LO) f[c][g] += fc;
          if (s & G_HI) f[c][h] -= fc;
        }
        if (s & G_LO) scale[g] += std::fabs(fmag), smin[g] = std::min(smin[g], stretch);
        if (s & G_HI) scale[h] += std::fabs(fmag), smin[h] = std::min(smin[h], stretch);
      }
  }
};

// force error per site over the site's scale, worst site
double worst_force_error(const Grid &G, const Reference &R, const std::vector<double> &f)
{
  double worst = 0.0;
  for (int g = 0; g < G.gn; g++)
    for (int c = 0; c < 3; c++)
      if (R.scale[g] > 0)
        worst = std::max(worst, (double) (std::fabs(f[c * (G.gn + G_PAD) + g] - R.f[c][g]) / R.scale[g]));
  return worst;
}

// The single kernel's inputs and outputs: each site's displacement from its lattice position
// (i lc, j lc, k lc), taken in double and rounded, and float force arrays; after the kernel the
// forces as doubles in the layout of Grid::args (3 x (gn + G_PAD)).
struct SingleArrays {
  std::vector<float> u[3], fs[3];
  void attach(const Grid &G, GridArgs &a)
  {
    for (int c = 0; c < 3; c++) {
      u[c].assign(G.gn + G_PAD, 0.0f);
      fs[c].assign(G.gn + G_PAD, 0.0f);
    }
    for (int i = 0; i < G.n[0]; i++)
      for (int j = 0; j < G.n[1]; j++)
        for (int k = 0; k < G.n[2]; k++) {
          const int g = G.site(i, j, k);
          const double p[3] = {i * G.lc, j * G.lc, k * G.lc}, q[3] = {G.x[g], G.y[g], G.z[g]};
          for (int c = 0; c < 3; c++) u[c][g] = static_cast<float>(q[c] - p[c]);
        }
    a.ux = u[0].data(), a.uy = u[1].data(), a.uz = u[2].data();
    a.fxs = fs[0].data(), a.fys = fs[1].data(), a.fzs = fs[2].data();
  }
  std::vector<double> forces(const Grid &G) const
  {
    std::vector<double> f(3 * static_cast<size_t>(G.gn + G_PAD), 0.0);
    for (int c = 0; c < 3; c++)
      for (int g = 0; g < G.gn; g++) f[c * (G.gn + G_PAD) + g] = fs[c][g];
    return f;
  }
};

// Every breaking decision the kernel made that is not within tol of the threshold is the exact
// one; returns how many were checked.
int check_decisions(const Reference &R, const std::vector<long> &breaks, long double tol)
{
  const std::set<long> got(breaks.begin(), breaks.end());
  int decided = 0;
  for (size_t b = 0; b < R.st.size(); b++) {
    if (std::isnan((double) R.st[b]) || std::fabs(R.st[b] - R.thr[b]) < tol) continue;
    EXPECT_EQ(got.count(static_cast<long>(b)) == 1, R.st[b] > R.thr[b]) << "slot " << b;
    decided++;
  }
  return decided;
}

}    // namespace

TEST(GridKernel, DoubleKernelIsTheBruteForceSumInEveryBlocking)
{
  if (!grid_kernels_available()) GTEST_SKIP() << "the lattice-grid kernels need AVX-512 (F, VL)";
  Grid G(11, 3e-3, 0.0);
  const Reference R(G);
  std::vector<double> f, smax, fref;
  std::vector<float> smin, hi, lo;
  std::vector<long> ref_breaks;
  for (int block : {16, 48, 4096}) {
    for (bool gather : {false, true}) {
      GridArgs a = G.args(f, smax, smin, hi, lo);
      a.block = block;
      a.gather = gather;
      std::vector<long> breaks;
      grid_forces_double(a, breaks);
      // double arithmetic: the stretch r / r0 - 1 loses ~3 digits to cancellation, as in peri/pmb
      EXPECT_LT(worst_force_error(G, R, f), 1e-12) << "block " << block;
      for (int g = 0; g < G.gn; g++)
        if (std::isfinite((double) R.smin[g])) EXPECT_NEAR(-smax[g], (double) R.smin[g], 1e-15);
      std::sort(breaks.begin(), breaks.end());
      std::vector<long> want;
      for (size_t b = 0; b < R.st.size(); b++)
        if (!std::isnan((double) R.st[b]) && R.st[b] > R.thr[b]) want.push_back(static_cast<long>(b));
      EXPECT_EQ(breaks, want) << "block " << block;
      EXPECT_GT(want.size(), 10u);    // the test breaks bonds
      EXPECT_LT(want.size(), R.st.size() / 2);
      // the same bonds, forces to the last bits whatever the blocking (only the order of sums moves)
      if (fref.empty()) fref = f;
      for (size_t k = 0; k < f.size(); k++) EXPECT_NEAR(f[k], fref[k], 1e-9 * G.ks0 * 1e-3);
    }
  }
}

TEST(GridKernel, EachBlockLooksItsBondsUpInItsOwnTable)
{
  // r0 tables per block of 48 sites, each with its own class order and stiffness, every other one
  // with more classes than the permute registers hold: both kernels, blocked as the tables, are
  // the brute-force sum over the bonds with each block's values (a kernel reading another block's
  // table would be off by 5 % of a force or more).
  if (!grid_kernels_available()) GTEST_SKIP() << "the lattice-grid kernels need AVX-512 (F, VL)";
  Grid G(23, 3e-3, 0.0);
  G.split_tables(48);
  ASSERT_GT(G.tab_blocks, 4);
  const Reference R(G);
  std::vector<long> want;
  for (size_t b = 0; b < R.st.size(); b++)
    if (!std::isnan((double) R.st[b]) && R.st[b] > R.thr[b]) want.push_back(static_cast<long>(b));
  ASSERT_GT(want.size(), 10u);
  for (bool mixed : {false, true}) {
    std::vector<double> f, smax;
    std::vector<float> smin, hi, lo;
    GridArgs a = G.args(f, smax, smin, hi, lo);
    a.block = 48;
    std::vector<long> breaks;
    if (mixed) grid_forces_mixed(a, breaks);
    else grid_forces_double(a, breaks);
    EXPECT_LT(worst_force_error(G, R, f), mixed ? 2e-6 : 1e-12) << (mixed ? "mixed" : "double");
    std::sort(breaks.begin(), breaks.end());
    if (!mixed) EXPECT_EQ(breaks, want);
  }
}

TEST(GridKernel, BothKernelsAreTheModelBondByBond)
{
  // The hand-vectorised kernels translate pmb/pmb.h: per bond the model's stretch, force and
  // breaking rule (older hosts: stretch > min(s0_i, s0_j)) and threshold statistic, summed per
  // site. The double kernel must give the model's stretches bit for bit (its statistic is a max of
  // them) and the model's breaks exactly; the mixed kernel the model's forces to single precision.
  if (!grid_kernels_available()) GTEST_SKIP() << "the lattice-grid kernels need AVX-512 (F, VL)";
  Grid G(17, 3e-3, 0.0);
  const int gn = G.gn, nd = static_cast<int>(G.goff.size());
  std::vector<double> mf[3], scale(gn, 0.0), mstat(gn, -INFINITY);
  for (auto &v : mf) v.assign(gn, 0.0);
  std::vector<long> mbreaks;
  for (int d = 0; d < nd; d++)
    for (int g = 0; g + G.goff[d] < gn; g++) {
      const uint8_t sl = G.slot[static_cast<size_t>(d) * gn + g];
      if (!(sl & (G_LO | G_HI))) continue;
      const int h = g + G.goff[d];
      const double dx = G.x[g] - G.x[h], dy = G.y[g] - G.y[h], dz = G.z[g] - G.z[h];
      const double r0 = G.table(d, g)[sl & G_CLS], ks = G.table(d, g)[G_NCLS + (sl & G_CLS)];
      const pmb::Bond b = pmb::bond(dx * dx + dy * dy + dz * dz, r0, ks);
      const double del[3] = {dx, dy, dz};
      for (int c = 0; c < 3; c++) {
        if (sl & G_LO) mf[c][g] += b.fbond * del[c];
        if (sl & G_HI) mf[c][h] -= b.fbond * del[c];
      }
      const double cand = pmb::threshold_candidate(0.0, 1.0, b.stretch);    // G.args: s00 0, alpha 1
      for (const int e : {g, h})
        if (sl & (e == g ? G_LO : G_HI)) {
          scale[e] += std::fabs(b.rk);
          mstat[e] = std::max(mstat[e], cand);
        }
      if (pmb::breaks_min_s0(b.stretch, G.s0[g], G.s0[h])) mbreaks.push_back(static_cast<long>(d) * gn + g);
    }
  ASSERT_GT(mbreaks.size(), 10u);
  for (bool mixed : {false, true}) {
    std::vector<double> f, smax;
    std::vector<float> smin, hi, lo;
    GridArgs a = G.args(f, smax, smin, hi, lo);
    std::vector<long> breaks;
    if (mixed) grid_forces_mixed(a, breaks);
    else grid_forces_double(a, breaks);
    double worst = 0.0;
    for (int g = 0; g < gn; g++)
      for (int c = 0; c < 3; c++)
        if (scale[g] > 0) worst = std::max(worst, std::fabs(f[c * (gn + G_PAD) + g] - mf[c][g]) / scale[g]);
    EXPECT_LT(worst, mixed ? 2e-6 : 1e-14) << (mixed ? "mixed" : "double");
    std::sort(breaks.begin(), breaks.end());
    if (mixed) continue;
    EXPECT_EQ(breaks, mbreaks);
    for (int g = 0; g < gn; g++)
      if (std::isfinite(mstat[g])) EXPECT_EQ(smax[g], mstat[g]) << "site " << g;
  }
}

TEST(GridKernel, MixedKernelKeepsSinglePrecisionRelativeToTheStretch)
{
  if (!grid_kernels_available()) GTEST_SKIP() << "the lattice-grid kernels need AVX-512 (F, VL)";
  // random strains of a few 1e-3 with and without a rigid shift of 3 mm (three bond lengths)
  for (double shift : {0.0, 3e-3}) {
    Grid G(5, 3e-3, shift);
    const Reference R(G);
    std::vector<double> f, smax;
    std::vector<float> smin, hi, lo;
    GridArgs a = G.args(f, smax, smin, hi, lo);
    a.block = 64;
    std::vector<long> breaks;
    grid_forces_mixed(a, breaks);
    EXPECT_LT(worst_force_error(G, R, f), 2e-6) << "shift " << shift;
    for (int g = 0; g < G.gn; g++)
      if (std::isfinite((double) R.smin[g]))
        EXPECT_NEAR(smin[g], (double) R.smin[g], 1e-6 * std::fabs((double) R.smin[g]) + 1e-12);
    // every decision that is not within rounding of the threshold is the exact one
    const std::set<long> got(breaks.begin(), breaks.end());
    int decided = 0;
    for (size_t b = 0; b < R.st.size(); b++) {
      if (std::isnan((double) R.st[b]) || std::fabs(R.st[b] - R.thr[b]) < 1e-6 * R.thr[b]) continue;
      EXPECT_EQ(got.count(static_cast<long>(b)) == 1, R.st[b] > R.thr[b]) << "slot " << b;
      decided++;
    }
    EXPECT_GT(decided, 1000);
  }
}

// An isotropic strain of 1e-7 (an elastic wave far from the crack) on a plate shifted by `shift`:
// every bond's stretch is 1e-7 to 1e-5 of itself, nothing breaks, the forces are the brute-force
// sum to 2e-5 of the site's bond-force scale. The mixed or the single kernel.
static void expect_small_strain_resolved(double shift, bool single)
{
  Grid G(3, 1e-7, shift, true);
  std::vector<double> f, smax;
  std::vector<float> smin, hi, lo;
  GridArgs a = G.args(f, smax, smin, hi, lo);
  SingleArrays S;
  S.attach(G, a);
  std::vector<long> breaks;
  (single ? grid_forces_single : grid_forces_mixed)(a, breaks);
  EXPECT_TRUE(breaks.empty());
  int seen = 0;
  for (int g = 0; g < G.gn; g++)
    if (std::isfinite(smin[g])) {
      EXPECT_NEAR(smin[g], 1e-7, 1e-7 * 1e-5);
      seen++;
    }
  EXPECT_GT(seen, G.gn / 2);
  const Reference R(G);
  EXPECT_LT(worst_force_error(G, R, single ? S.forces(G) : f), 2e-5);
}

TEST(GridKernel, MixedKernelResolvesSmallStrainsUnderLargeRigidMotion)
{
  if (!grid_kernels_available()) GTEST_SKIP() << "the lattice-grid kernels need AVX-512 (F, VL)";
  // under a rigid shift of 3 mm: a stretch from single-precision lengths would be off by ~100 %
  expect_small_strain_resolved(3e-3, false);
}

TEST(GridKernel, EveryBondIsReportedWhenEveryThresholdIsBelowItsStretch)
{
  if (!grid_kernels_available()) GTEST_SKIP() << "the lattice-grid kernels need AVX-512 (F, VL)";
  // thresholds of -1: every bond with a local end breaks, so each vector of a pass has break
  // candidates in all its lanes, in every kernel and blocking (short passes and long ones)
  Grid G(13, 3e-3, 0.0);
  for (double &t : G.s0) t = -1.0;
  std::vector<long> want;
  for (size_t b = 0; b < G.goff.size() * G.gn; b++)
    if (G.slot[b] & (G_LO | G_HI)) want.push_back(static_cast<long>(b));
  ASSERT_GT(want.size(), 1000u);
  for (int kernel : {0, 1, 2})
    for (int block : {16, 48, 4096}) {
      std::vector<double> f, smax;
      std::vector<float> smin, hi, lo;
      GridArgs a = G.args(f, smax, smin, hi, lo);
      SingleArrays S;
      S.attach(G, a);
      a.block = block;
      std::vector<long> breaks;
      (kernel == 2 ? grid_forces_single : kernel == 1 ? grid_forces_mixed : grid_forces_double)(a, breaks);
      std::sort(breaks.begin(), breaks.end());
      EXPECT_EQ(breaks, want) << "kernel " << kernel << ", block " << block;
    }
}

TEST(GridKernel, SingleKernelIsTheBruteForceSumToSinglePrecision)
{
  // Strains of a few 1e-3 with and without a rigid shift of 3 mm (three bond lengths), every
  // blocking and both lookups: forces to single precision of the site's bond forces, the smallest
  // stretch to single precision plus the rounding of the displacements (6e-8 |u| / r0, |u| up to
  // 3 mm here), and every decision outside that rounding the exact one.
  if (!grid_kernels_available()) GTEST_SKIP() << "the lattice-grid kernels need AVX-512 (F, VL)";
  for (double shift : {0.0, 3e-3}) {
    Grid G(5, 3e-3, shift);
    const Reference R(G);
    const double ustretch = 6e-8 * (shift + 4e-3 * 8.0 * G.lc) / G.lc;    // |u| / r0 bound times 2^-24
    for (int block : {16, 4096})
      for (bool gather : {false, true}) {
        std::vector<double> f, smax;
        std::vector<float> smin, hi, lo;
        GridArgs a = G.args(f, smax, smin, hi, lo);
        SingleArrays S;
        S.attach(G, a);
        a.block = block;
        a.gather = gather;
        std::vector<long> breaks;
        grid_forces_single(a, breaks);
        for (double v : f) ASSERT_EQ(v, 0.0);    // the double force arrays are not touched
        // single-precision sums, plus the displacements' rounding relative to the strain (3e-3)
        EXPECT_LT(worst_force_error(G, R, S.forces(G)), 1e-6 + ustretch / 3e-3) << "shift " << shift;
        for (int g = 0; g < G.gn; g++)
          if (std::isfinite((double) R.smin[g]))
            EXPECT_NEAR(smin[g], (double) R.smin[g], 1e-6 * std::fabs((double) R.smin[g]) + 2.0 * ustretch);
        EXPECT_GT(check_decisions(R, breaks, 1e-6 * 3e-3 + 2.0 * ustretch), 1000);
        EXPECT_GT(breaks.size(), 10u);
      }
  }
}

TEST(GridKernel, SingleKernelResolvesSmallStrainsOfAPlateAtRest)
{
  // at its reference place the displacements are 1e-10 m, so eta = u_lo - u_hi keeps single
  // precision relative to the stretch itself, as in the mixed kernel
  if (!grid_kernels_available()) GTEST_SKIP() << "the lattice-grid kernels need AVX-512 (F, VL)";
  expect_small_strain_resolved(0.0, true);
}

TEST(GridKernel, SingleKernelStretchErrorUnderRigidMotionIsTheDisplacementsRounding)
{
  // The same strain of 1e-7 on the plate moved by 3 mm: each displacement carries the rounding
  // of 3 mm to single precision (up to 2^-24 x 3 mm = 1.8e-10 m), so the stretch is off by up
  // to 2 x 1.8e-10 m / r0 (3.6e-7 at r0 = 1 mm), about the size of this strain, but never more:
  // the bound the kernel's documentation states, far below the critical stretch of steel (~1e-2).
  if (!grid_kernels_available()) GTEST_SKIP() << "the lattice-grid kernels need AVX-512 (F, VL)";
  Grid G(3, 1e-7, 3e-3, true);
  std::vector<double> f, smax;
  std::vector<float> smin, hi, lo;
  GridArgs a = G.args(f, smax, smin, hi, lo);
  SingleArrays S;
  S.attach(G, a);
  std::vector<long> breaks;
  grid_forces_single(a, breaks);
  EXPECT_TRUE(breaks.empty());
  const double bound = 2.0 * std::ldexp(3.1e-3, -24) / G.lc;
  double worst = 0.0;
  for (int g = 0; g < G.gn; g++)
    if (std::isfinite(smin[g])) worst = std::max(worst, std::fabs(smin[g] - 1e-7));
  EXPECT_LT(worst, bound);
  EXPECT_GT(worst, 1e-3 * bound);    // the rounding is there: the test sees the effect it bounds
}

// One threshold for all sites (s0_uniform, the per-site array not read): the bonds whose stretch
// exceeds it break (checked against the brute-force stretches), and forces, statistic and breaks
// are those of the kernel that reads the same threshold at every site, bit for bit, with and
// without the energy and virial sums, in every blocking.
TEST(GridKernel, DoubleKernelWithOneThresholdBreaksByItWithoutReadingTheArray)
{
  if (!grid_kernels_available()) GTEST_SKIP() << "the lattice-grid kernels need AVX-512 (F, VL)";
  Grid G(17, 3e-3, 0.0);
  const Reference R(G);
  const double t = 1.0e-3;    // inside the spread of the stretches: some bonds break, most not
  for (double &v : G.s0) v = t;
  std::vector<long> want;
  for (size_t b = 0; b < R.st.size(); b++)
    if (G.slot[b] & (G_LO | G_HI) && R.st[b] > t) want.push_back(static_cast<long>(b));
  ASSERT_GT(want.size(), 50u);
  ASSERT_LT(want.size() * 4, R.st.size());
  for (bool ev : {false, true})
    for (int block : {16, 4096}) {
      std::vector<double> f1, sm1, f2, sm2;
      std::vector<float> smin, hi, lo;
      GridArgs a1 = G.args(f1, sm1, smin, hi, lo);
      a1.block = block;
      a1.eng = a1.vir = ev;
      std::vector<long> b1, b2;
      grid_forces_double(a1, b1);
      std::vector<double> poison(G.s0.size(), std::nan(""));
      GridArgs a2 = G.args(f2, sm2, smin, hi, lo);
      a2.block = block;
      a2.eng = a2.vir = ev;
      a2.s0 = poison.data();
      a2.s0_uniform = true;
      a2.s0_value = t;
      grid_forces_double(a2, b2);
      EXPECT_EQ(b1, b2);
      EXPECT_EQ(0, std::memcmp(f1.data(), f2.data(), f1.size() * sizeof(double)));
      EXPECT_EQ(0, std::memcmp(sm1.data(), sm2.data(), sm1.size() * sizeof(double)));
      EXPECT_EQ(a1.esum, a2.esum);
      std::sort(b2.begin(), b2.end());
      EXPECT_EQ(b2, want) << "block " << block << (ev ? ", energy and virial" : "");
    }
}

// The same for the mixed and single kernels: with one threshold for all they compare with its
// float pair instead of loading the pairs of both ends (poisoned here), and give the same forces,
// statistic and breaks, bit for bit, as with the pairs loaded; the decisions away from rounding
// of the threshold are the exact ones.
TEST(GridKernel, FloatKernelsWithOneThresholdBreakByItWithoutReadingTheArrays)
{
  if (!grid_kernels_available()) GTEST_SKIP() << "the lattice-grid kernels need AVX-512 (F, VL)";
  Grid G(17, 3e-3, 0.0);
  const double t = 1.0e-3;
  for (double &v : G.s0) v = t;
  const Reference R(G);
  for (bool single : {false, true})
    for (int block : {16, 4096}) {
      std::vector<double> f1, sm1, f2, sm2;
      std::vector<float> smin1, hi1, lo1, smin2, hi2, lo2;
      GridArgs a1 = G.args(f1, sm1, smin1, hi1, lo1), a2 = G.args(f2, sm2, smin2, hi2, lo2);
      SingleArrays S1, S2;
      S1.attach(G, a1);
      S2.attach(G, a2);
      a1.block = a2.block = block;
      std::fill(hi2.begin(), hi2.end(), std::nanf(""));
      std::fill(lo2.begin(), lo2.end(), std::nanf(""));
      a2.s0_uniform = true;
      a2.s0_value = t;
      std::vector<long> b1, b2;
      (single ? grid_forces_single : grid_forces_mixed)(a1, b1);
      (single ? grid_forces_single : grid_forces_mixed)(a2, b2);
      EXPECT_EQ(b1, b2) << (single ? "single" : "mixed") << ", block " << block;
      EXPECT_EQ(0, std::memcmp(f1.data(), f2.data(), f1.size() * sizeof(double)));
      EXPECT_EQ(0, std::memcmp(smin1.data(), smin2.data(), smin1.size() * sizeof(float)));
      for (int c = 0; c < 3; c++) EXPECT_EQ(0, std::memcmp(S1.fs[c].data(), S2.fs[c].data(), S1.fs[c].size() * sizeof(float)));
      EXPECT_GT(check_decisions(R, b2, 1e-6 * t), 1000);
      EXPECT_GT(b2.size(), 50u);
    }
}

// Brute force in long double: a bond of stiffness factor k and stretch s stores w = k s^2 r0 / 2
// (the PMB micro-potential times the volume in k); its virial is f (x) b with the force
// f = -k s b / r on the lower end, scaled by the volume fraction vf. Each local end holds half of
// both.
struct BondSums {
  long double e = 0.0L, w[6] = {0, 0, 0, 0, 0, 0};
  long double wscale() const { return std::fabs(w[0]) + std::fabs(w[1]) + std::fabs(w[2]); }
};
BondSums bond_sums(const Grid &G, double vf)
{
  const int gn = G.gn, nd = static_cast<int>(G.goff.size());
  BondSums S;
  long double &e = S.e, *w = S.w;
  const int pa[6] = {0, 1, 2, 0, 0, 1}, pb[6] = {0, 1, 2, 1, 2, 2};
  for (int d = 0; d < nd; d++)
    for (int g = 0; g + G.goff[d] < gn; g++) {
      const uint8_t sl = G.slot[static_cast<size_t>(d) * gn + g];
      const int halves = (sl & G_LO ? 1 : 0) + (sl & G_HI ? 1 : 0);
      if (!halves) continue;
      const int h = g + G.goff[d];
      const long double b[3] = {(long double) G.x[g] - G.x[h], (long double) G.y[g] - G.y[h], (long double) G.z[g] - G.z[h]};
      const long double r = std::sqrt(b[0] * b[0] + b[1] * b[1] + b[2] * b[2]);
      const long double r0 = G.table(d, g)[sl & G_CLS], k = G.table(d, g)[G_NCLS + (sl & G_CLS)];
      const long double st = (r - r0) / r0;
      e += 0.5L * halves * (0.5L * k * st * st * r0);
      for (int c = 0; c < 6; c++) w[c] += 0.5L * halves * vf * (-k * st / r) * b[pa[c]] * b[pb[c]];
    }
  return S;
}

TEST(GridKernel, DoubleKernelEnergyAndVirialAreTheBondSumsAndLeaveTheForcesAlone)
{
  if (!grid_kernels_available()) GTEST_SKIP() << "the lattice-grid kernels need AVX-512 (F, VL)";
  Grid G(17, 3e-3, 0.0);
  const double vf = 0.75;
  const BondSums S = bond_sums(G, vf);
  std::vector<double> f0, f1, smax0, smax1;
  std::vector<float> smin, hi, lo;
  std::vector<long> br0, br1;
  GridArgs a0 = G.args(f0, smax0, smin, hi, lo);
  a0.block = 48;
  grid_forces_double(a0, br0);
  GridArgs a1 = G.args(f1, smax1, smin, hi, lo);
  a1.block = 48;
  a1.eng = a1.vir = true;
  a1.vf = vf;
  grid_forces_double(a1, br1);
  ASSERT_GT(S.e, 0.0L);
  EXPECT_NEAR(a1.esum, (double) S.e, 1e-9 * (double) S.e);
  for (int c = 0; c < 6; c++) EXPECT_NEAR(a1.vsum[c], (double) S.w[c], 1e-9 * (double) S.wscale()) << "virial " << c;
  // the sums do not change what the pass does otherwise
  EXPECT_EQ(f1, f0);
  EXPECT_EQ(smax1, smax0);
  EXPECT_EQ(br1, br0);
  EXPECT_GT(br0.size(), 10u);
}

TEST(GridKernel, SingleKernelEnergyAndVirialAreTheBondSumsToSinglePrecision)
{
  // Summed per bond and per row in single precision: within 1e-5 of the brute-force sums, plus
  // the rounding of the displacements relative to the strain (a rigid shift of 3 mm moves each
  // stretch by ~6e-8 |u| / r0, a virial by that over the strain of 3e-3, an energy twice that),
  // in every blocking; the forces, statistic and breaks those of the pass without the sums, bit
  // for bit.
  if (!grid_kernels_available()) GTEST_SKIP() << "the lattice-grid kernels need AVX-512 (F, VL)";
  for (double shift : {0.0, 3e-3}) {
    Grid G(17, 3e-3, shift);
    const double vf = 0.75;
    const BondSums S = bond_sums(G, vf);
    ASSERT_GT(S.e, 0.0L);
    const double urel = 6e-8 * (shift + 4e-3 * 8.0 * G.lc) / G.lc / 3e-3;    // as SingleKernelIsTheBruteForceSum...
    for (int block : {48, 4096}) {
      std::vector<double> f0, f1, smax0, smax1;
      std::vector<float> smin0, smin1, hi, lo;
      SingleArrays A0, A1;
      std::vector<long> br0, br1;
      GridArgs a0 = G.args(f0, smax0, smin0, hi, lo);
      A0.attach(G, a0);
      a0.block = block;
      a0.vf = vf;
      grid_forces_single(a0, br0);
      EXPECT_EQ(a0.esum, 0.0);    // not wanted, not summed
      GridArgs a1 = G.args(f1, smax1, smin1, hi, lo);
      A1.attach(G, a1);
      a1.block = block;
      a1.vf = vf;
      a1.eng = a1.vir = true;
      grid_forces_single(a1, br1);
      EXPECT_NEAR(a1.esum, (double) S.e, (1e-5 + 2.0 * urel) * (double) S.e) << "shift " << shift << ", block " << block;
      for (int c = 0; c < 6; c++)
        EXPECT_NEAR(a1.vsum[c], (double) S.w[c], (1e-5 + urel) * (double) S.wscale())
            << "virial " << c << ", shift " << shift;
      // the energy is not that of the double kernel to the last bits (a test that would pass
      // with the double kernel's sums copied could not tell)
      std::vector<double> fd, smaxd;
      std::vector<float> smind, hid, lod;
      std::vector<long> brd;
      GridArgs ad = G.args(fd, smaxd, smind, hid, lod);
      ad.block = block;
      ad.vf = vf;
      ad.eng = ad.vir = true;
      grid_forces_double(ad, brd);
      EXPECT_NEAR(ad.esum, (double) S.e, 1e-9 * (double) S.e);
      EXPECT_NE(a1.esum, ad.esum);
      for (int c = 0; c < 3; c++) EXPECT_EQ(A1.fs[c], A0.fs[c]);
      EXPECT_EQ(smin1, smin0);
      EXPECT_EQ(br1, br0);
      EXPECT_GT(br0.size(), 10u);
    }
  }
}

TEST(GridKernel, SiteArraysStartOnCacheLinesAtEightPlacesInTheirPages)
{
  // eight arrays allocated one after the other (as the pair allocates x, y, z, s0, fx, fy, fz,
  // smax): each on a cache line, no two at the same place in a 4 KiB page, each usable to its end
  std::vector<site_vector<double>> v(8);
  std::set<uintptr_t> places;
  for (auto &a : v) {
    a.assign(100003, 1.0);
    const uintptr_t p = reinterpret_cast<uintptr_t>(a.data());
    EXPECT_EQ(p % 64, 0u);
    places.insert(p % 4096);
  }
  EXPECT_EQ(places.size(), 8u);
  for (size_t k = 0; k < v.size(); k++) v[k].back() = static_cast<double>(k);
  for (size_t k = 0; k < v.size(); k++) EXPECT_EQ(v[k].back(), static_cast<double>(k));
  site_vector<float> f(7, 2.0f);    // another type, and a reallocation
  f.resize(1 << 20, 3.0f);
  EXPECT_EQ(reinterpret_cast<uintptr_t>(f.data()) % 64, 0u);
  EXPECT_EQ(f[6], 2.0f);
  EXPECT_EQ(f.back(), 3.0f);
}

// The contact candidates of one direction: every site whose pair with the site off further has
// a squared distance not at or above the reach (NaN included), in site order, for offsets below
// and above a vector's width and a site count that is not a whole number of vectors; pairs at
// exactly the reach are not returned, and sites given the far-apart positions of empty sites
// (1e300 and more) never are.
TEST(GridKernel, ContactSitesAreThePairsBelowTheReach)
{
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const int gn = 1003;
  const double reach = 1.0 / 64.0;    // r^2 of 1/8: exact
  std::vector<double> x(gn + G_PAD), y(gn + G_PAD), z(gn + G_PAD);
  for (int g = 0; g < gn; g++) {
    // on multiples of 2^-6 near a line, so that many pairs sit exactly at the reach
    x[g] = std::floor(64.0 * (0.1 * g + 0.3 * u(rng))) / 64.0;
    y[g] = std::floor(64.0 * 0.2 * u(rng)) / 64.0;
    z[g] = 0.0;
    if (g % 97 == 5) x[g] = y[g] = z[g] = 1e300 * (1.0 + static_cast<double>(g) / gn);    // empty
  }
  for (int g = 10; g + 1 < gn; g += 50) x[g + 1] = x[g] + 0.125, y[g + 1] = y[g], z[g + 1] = z[g];    // at the reach
  y[400] = std::nan("");
  for (const int off : {1, 3, 8, 13}) {
    std::vector<int> want, got;
    int at = 0;
    for (int g = 0; g + off < gn; g++) {
      const double dx = x[g] - x[g + off], dy = y[g] - y[g + off], dz = z[g] - z[g + off];
      const double rsq = dx * dx + dy * dy + dz * dz;
      at += rsq == reach;
      if (!(rsq >= reach)) want.push_back(g);
      if (g % 97 == 5 || (g + off) % 97 == 5) EXPECT_TRUE(std::isinf(rsq));
    }
    grid_contact_sites(x.data(), y.data(), z.data(), gn, off, reach, got);
    EXPECT_EQ(got, want) << "off " << off;
    if (off == 1) {
      EXPECT_GE(at, 15);
      EXPECT_GT(want.size(), 50u);
      EXPECT_TRUE(std::find(want.begin(), want.end(), 400) != want.end());    // NaN: kept
    }
  }
}

TEST(GridKernel, ThresholdSplitsIntoTwoFloats)
{
  for (double s : {1.0e-3, 5.7e-3, -2.2e-3, 0.0, 1.0 / 3.0}) {
    float hi, lo;
    split_threshold(s, hi, lo);
    EXPECT_NEAR((double) hi + (double) lo, s, std::fabs(s) * 1e-14);
  }
  float hi, lo;
  split_threshold(DBL_MAX, hi, lo);    // an atom without bonds: never breaks
  EXPECT_TRUE(std::isinf(hi) && hi > 0 && lo == 0.0f);
  split_threshold(-DBL_MAX, hi, lo);
  EXPECT_TRUE(std::isinf(hi) && hi < 0 && lo == 0.0f);
}

TEST(GridLayout, LatticeCoordinatesWithinRoundOffOnly)
{
  const double xref[3] = {-0.1, 0.0, 0.002}, lc = 1e-3;
  int l[3];
  const double on[3] = {-0.1 + 37 * lc, 12 * lc * (1 + 1e-12), 0.002};
  ASSERT_TRUE(lattice_coords(on, xref, lc, l));
  EXPECT_EQ(l[0], 37);
  EXPECT_EQ(l[1], 12);
  EXPECT_EQ(l[2], 0);
  const double off[3] = {-0.1 + 37.5 * lc, 0.0, 0.002};    // half a spacing off
  EXPECT_FALSE(lattice_coords(off, xref, lc, l));
}

TEST(GridLayout, ShapeKeepsTheThinnestExtentFastestAndTheMarginInsideTheSystem)
{
  // a plate 201 x 101 x 9 sites, this rank holding x 90..150: 8 sites of margin along x only
  const int lo[3] = {90, 0, 0}, hi[3] = {150, 100, 8}, top[3] = {200, 100, 8};
  const GridShape s = grid_shape(lo, hi, top, 8);
  EXPECT_EQ(s.lo[0], 82);
  EXPECT_EQ(s.ext[0], 150 + 8 - 82 + 1);
  EXPECT_EQ(s.lo[1], 0);
  EXPECT_EQ(s.ext[1], 101);    // not beyond the system
  EXPECT_EQ(s.stride[2], 1);   // z (9 sites) fastest, then x (77), then y (101)
  EXPECT_EQ(s.stride[0], 9);
  EXPECT_EQ(s.stride[1], 9 * 77);
  EXPECT_EQ(s.sites, 9.0 * 77 * 101);
  EXPECT_EQ(s.order[0], 2);
  EXPECT_EQ(s.order[1], 0);
  EXPECT_EQ(s.order[2], 1);
  // a one-layer plate: the layer's axis (extent 1) ahead of the others, so that a count of the
  // sites' coordinates in site order carries past it at once
  const int hi1[3] = {150, 100, 0}, top1[3] = {200, 100, 0};
  const GridShape t = grid_shape(lo, hi1, top1, 8);
  EXPECT_EQ(t.order[0], 2);
  long site = 0;
  int l[3] = {t.lo[0], t.lo[1], t.lo[2]};
  for (; site < 1000; site++) {    // count along the order, as GridPath::copy_in does
    long at = 0;
    for (int c = 0; c < 3; c++) at += (l[c] - t.lo[c]) * t.stride[c];
    ASSERT_EQ(at, site);
    for (const int c : t.order) {
      if (++l[c] < t.lo[c] + t.ext[c]) break;
      l[c] = t.lo[c];
    }
  }
}

TEST(GridLayout, DirectionsAreOrientedPairsWithExactR0Classes)
{
  GridDirections dirs;
  const long stride[3] = {9 * 77, 1, 9};
  const double lc = 1e-3;
  dirs.reset(3, stride, lc, 9 * 77 * 101, 4096);
  const int a[3] = {5, 5, 5}, b[3] = {6, 4, 7};
  bool lower, added;
  const int d = dirs.find(a, b, lower, added);
  ASSERT_GE(d, 0);
  EXPECT_TRUE(added);
  // the same bond seen from its other end: the same direction, the other end lower
  bool lower2, added2;
  EXPECT_EQ(dirs.find(b, a, lower2, added2), d);
  EXPECT_FALSE(added2);
  EXPECT_NE(lower, lower2);
  // the upper end lies at a positive site offset; xi = x0_lo - x0_hi
  const int *lo = lower ? a : b, *hi = lower ? b : a;
  long o = 0;
  for (int c = 0; c < 3; c++) o += (hi[c] - lo[c]) * stride[c];
  EXPECT_EQ(dirs.offset(d), o);
  for (int c = 0; c < 3; c++) EXPECT_DOUBLE_EQ(dirs.xi()[3 * d + c], (lo[c] - hi[c]) * lc);
  // beyond R, or the same site: no direction
  const int far[3] = {9, 5, 5};
  EXPECT_EQ(dirs.find(a, far, lower, added), -1);
  EXPECT_EQ(dirs.find(a, a, lower, added), -1);
  // r0 classes: one per bit pattern and block of sites, up to the limit, each with the stiffness
  // it was made with (also when made later, as a migrating atom's bonds are)
  const double r0 = std::sqrt(6.0) * lc;
  EXPECT_EQ(dirs.r0_class(d, 100, r0, 7.0, 2), 0);
  EXPECT_EQ(dirs.r0_class(d, 4095, r0, 7.0, 2), 0);
  EXPECT_EQ(dirs.r0_class(d, 7, std::nextafter(r0, 1.0), 8.0, 2), 1);
  EXPECT_EQ(dirs.r0_class(d, 0, std::nextafter(r0, 0.0), 9.0, 2), -1);
  EXPECT_EQ(dirs.table(d, 0)[1], std::nextafter(r0, 1.0));
  EXPECT_EQ(dirs.table(d, 0)[G_NCLS + 1], 8.0);
  // another block of sites has its own table
  EXPECT_EQ(dirs.blocks(), (9 * 77 * 101 + 4095) / 4096);
  EXPECT_EQ(dirs.r0_class(d, 4096, std::nextafter(r0, 0.0), 9.0, 2), 0);
  EXPECT_EQ(dirs.table(d, 5000)[0], std::nextafter(r0, 0.0));
  EXPECT_EQ(dirs.table(d, 5000)[G_NCLS], 9.0);
  EXPECT_EQ(dirs.table(d, 100)[0], r0);
  EXPECT_EQ(dirs.most_classes(), 2);
  EXPECT_EQ(dirs.classes()[d * dirs.blocks() + 1], 1);
  // cleared classes are made afresh, the directions kept
  dirs.clear_classes();
  EXPECT_EQ(dirs.most_classes(), 0);
  EXPECT_EQ(dirs.find(a, b, lower, added), d);
  EXPECT_EQ(dirs.r0_class(d, 0, std::nextafter(r0, 0.0), 9.0, 2), 0);
  // every direction of a 3.015-spacing horizon: 122 neighbours, 61 directions
  dirs.reset(3, stride, lc, 9 * 77 * 101, 4096);
  for (int i = -3; i <= 3; i++)
    for (int j = -3; j <= 3; j++)
      for (int k = -3; k <= 3; k++) {
        const int q[3] = {5 + i, 5 + j, 5 + k};
        if (i * i + j * j + k * k <= 9 && (i || j || k)) ASSERT_GE(dirs.find(a, q, lower, added), 0);
      }
  EXPECT_EQ(dirs.size(), 61);
}

namespace {

// Synthetic partner rows: atoms 0..5 local, 6..7 ghosts, IDs = index + 1; ID 99 is a partner this
// rank does not see. r0 of bond (a, b) = 100 min + max, so that a moved entry can be followed.
struct Rows {
  mutable std::vector<std::vector<int>> p;
  mutable std::vector<std::vector<double>> r;
  std::vector<int> n, ids;
  Rows(const std::vector<std::pair<int, int>> &bonds, int natoms)
  {
    p.resize(natoms);
    r.resize(natoms);
    for (auto [a, b] : bonds)
      for (auto [u, v] : {std::pair<int, int>{a, b}, {b, a}}) {
        if (u >= 6) continue;    // only local rows exist
        p[u].push_back(v == 99 ? 99 : v + 1);
        r[u].push_back(100.0 * std::min(u, v) + std::max(u, v));
      }
    for (int i = 0; i < natoms; i++) {
      n.push_back(static_cast<int>(p[i].size()));
      ids.push_back(i + 1);
    }
  }
  // the interface of the host's bond rows (host/peri_bonds.h BondRows) that build_bond_cache uses
  int size(int i) const { return n[i]; }
  int tag(int i, int s) const { return p[i][s]; }
  double length(int i, int s) const { return r[i][s]; }
  void break_entry(int i, int s) const { p[i][s] = 0; }
  void set_entry(int i, int s, int t, double l) const
  {
    p[i][s] = t;
    r[i][s] = l;
  }
};

int id_map(int t) { return t == 99 ? -1 : t - 1; }

}    // namespace

TEST(BondCache, EachLocalBondOnceGhostBondsAtTheLocalEndRowsReordered)
{
  // rows deliberately out of order; (4, 99): a partner this rank cannot see
  const std::vector<std::pair<int, int>> bonds = {{0, 3}, {0, 1}, {2, 0}, {1, 2}, {5, 4}, {3, 6}, {4, 7}, {4, 99}, {5, 2}};
  Rows R(bonds, 8);
  BondCache c;
  ASSERT_TRUE(build_bond_cache(6, R.ids.data(), R, 4, id_map, true, c));
  // every bond with a local end evaluated exactly once per local half: local-local once with
  // BOTH at the lower index, local-ghost at the local end
  std::multiset<std::pair<int, int>> seen;
  for (int i = 0; i < 6; i++) {
    int prev = -1;
    for (int k = 0; k < c.off[i + 1] - c.off[i]; k++) {
      const int e = c.ent[c.off[i] + k], j = e & JMASK;
      EXPECT_GT(j, prev);    // by increasing index of the other end
      prev = j;
      EXPECT_EQ(R.p[i][k], j + 1);    // the row now starts with the evaluated bonds
      EXPECT_EQ(R.r[i][k], 100.0 * std::min(i, j) + std::max(i, j));    // r0 moved with its partner
      EXPECT_EQ((e & BOTH) != 0, j < 6);
      if (j < 6) EXPECT_LT(i, j);
      seen.insert({std::min(i, j), std::max(i, j)});
    }
  }
  const std::multiset<std::pair<int, int>> want = {{0, 1}, {0, 2}, {0, 3}, {1, 2}, {2, 5}, {3, 6}, {4, 5}, {4, 7}};
  EXPECT_EQ(seen, want);
  // the unseen partner is dropped (as peri/pmb does), the rows already in order are only read
  EXPECT_EQ(std::count(R.p[4].begin(), R.p[4].end(), 99), 0);
  EXPECT_GT(c.reordered, 0);
  const long first = c.reordered;
  ASSERT_TRUE(build_bond_cache(6, R.ids.data(), R, 4, id_map, true, c));
  EXPECT_EQ(c.reordered, first);
}

TEST(BondCache, ABondBrokenOnOneSideIsEvaluatedOnItsIntactSide)
{
  Rows R({{0, 1}, {1, 2}}, 8);
  R.p[2][0] = 0;    // bond (1, 2) cut at atom 2 only
  BondCache c;
  // the symmetric guess is caught by the fingerprint sums
  EXPECT_FALSE(build_bond_cache(6, R.ids.data(), R, 2, id_map, true, c));
  ASSERT_TRUE(build_bond_cache(6, R.ids.data(), R, 2, id_map, false, c));
  // atom 1: (1, 0) is evaluated at 0 with BOTH; its half of (1, 2) here, alone
  ASSERT_EQ(c.off[2] - c.off[1], 1);
  EXPECT_EQ(c.ent[c.off[1]], 2);    // j = 2 without BOTH
  EXPECT_EQ(c.off[3] - c.off[2], 0);    // atom 2: nothing
  EXPECT_EQ(c.ent[c.off[0]], 1 | BOTH);
}
