#include "fastpair/lps_kernel.h"
#include "fastpair/clones.h"

#include "lps/lps.h"
#include "pmb/pmb.h"

#include <cmath>

namespace pericrack {
namespace fastpair {

PERICRACK_CLONES
void lps_bond_vectors(int n, const int *__restrict j, const double *__restrict xf, const double *xi,
                      double *__restrict dx, double *__restrict dy, double *__restrict dz)
{
  const double x = xi[0], y = xi[1], z = xi[2];
  if (n % LPS_ROW_PAD) __builtin_unreachable();
#pragma omp simd
  for (int s = 0; s < n; s++) {
    const double *xj = xf + 3 * static_cast<long>(j[s]);
    dx[s] = x - xj[0];
    dy[s] = y - xj[1];
    dz[s] = z - xj[2];
  }
}

namespace {

template <bool UNI>
inline __attribute__((always_inline)) void dilatation_body(const LpsRow &b, double *__restrict term)
{
  const int *__restrict j = b.j;
  const double *__restrict dx = b.dx, *__restrict dy = b.dy, *__restrict dz = b.dz;
  const double *__restrict r0 = b.r0, *__restrict om = b.omega, *__restrict vf = b.vfrac;
  const double *__restrict dl = b.delta_of_type;
  const int *__restrict type = b.type;
  const double half_lc = b.half_lc, vf1 = b.vfrac1, d1 = b.delta1;
  const int n = b.n;
  if (n % LPS_ROW_PAD) __builtin_unreachable();
#pragma omp simd
  for (int s = 0; s < n; s++) {
    const double r = std::sqrt(dx[s] * dx[s] + dy[s] * dy[s] + dz[s] * dz[s]);
    const double e = pmb::extension(r, r0[s]);
    const double lam = pmb::horizon_scale(r0[s], UNI ? d1 : dl[type[j[s]]], half_lc);
    term[s] = lps::dilatation_term(om[s], r0[s], e, UNI ? vf1 : vf[j[s]], lam);
  }
}

template <bool UNI, bool SMIN>
inline __attribute__((always_inline)) void force_body(const LpsRow &b, double *__restrict fb,
                                                      double *__restrict stretch, double *__restrict eo,
                                                      double *__restrict lo, unsigned char *__restrict brk,
                                                      double *__restrict cand)
{
  const int *__restrict j = b.j;
  const double *__restrict dx = b.dx, *__restrict dy = b.dy, *__restrict dz = b.dz;
  const double *__restrict r0 = b.r0, *__restrict om = b.omega, *__restrict vf = b.vfrac;
  const double *__restrict dl = b.delta_of_type, *__restrict th = b.theta, *__restrict m = b.m;
  const int *__restrict type = b.type;
  const double half_lc = b.half_lc, th_i = b.theta_i, m_i = b.m_i, bulk = b.bulk, shear = b.shear;
  const double vf1 = b.vfrac1, d1 = b.delta1;
  const double *__restrict state = b.state, *__restrict s00t = b.s00_of_type, *__restrict alt = b.alpha_of_type;
  const double state_i = b.state_i, s00_1 = b.s00_1, alpha_1 = b.alpha_1;
  const int n = b.n;
  if (n % LPS_ROW_PAD) __builtin_unreachable();
#pragma omp simd
  for (int s = 0; s < n; s++) {
    const int k = j[s];
    const double r = std::sqrt(dx[s] * dx[s] + dy[s] * dy[s] + dz[s] * dz[s]);
    const double e = pmb::extension(r, r0[s]);
    const double lam = pmb::horizon_scale(r0[s], UNI ? d1 : dl[type[k]], half_lc);
    const double vj = UNI ? vf1 : vf[k];
    const double rk = lps::force_density(lps::dilatational_coefficient(bulk, shear, vj, lam),
                                         lps::deviatoric_coefficient(shear, vj, lam), om[s], r0[s], e, th_i, m_i,
                                         th[k], m[k]);
    fb[s] = pmb::force_factor(rk, r);
    stretch[s] = pmb::stretch(e, r0[s]);
    eo[s] = e;
    lo[s] = lam;
    const double st = pmb::stretch(e, r0[s]);
    const double s00 = UNI ? s00_1 : s00t[type[k]], alpha = UNI ? alpha_1 : alt[type[k]];
    brk[s] = SMIN ? pmb::breaks_smin(st, s00, alpha, state_i, state[k]) : pmb::breaks_min_s0(st, state_i, state[k]);
    cand[s] = pmb::threshold_candidate(s00, alpha, st);
  }
}

}    // namespace

PERICRACK_CLONES
void lps_dilatation_terms(const LpsRow &b, double *__restrict term)
{
  if (b.uniform) dilatation_body<true>(b, term);
  else dilatation_body<false>(b, term);
}

PERICRACK_CLONES
void lps_force_terms(const LpsRow &b, double *__restrict fb, double *__restrict stretch, double *__restrict e,
                     double *__restrict lambda, unsigned char *__restrict breaks, double *__restrict candidate)
{
  if (b.uniform && b.smin_rule) force_body<true, true>(b, fb, stretch, e, lambda, breaks, candidate);
  else if (b.uniform) force_body<true, false>(b, fb, stretch, e, lambda, breaks, candidate);
  else if (b.smin_rule) force_body<false, true>(b, fb, stretch, e, lambda, breaks, candidate);
  else force_body<false, false>(b, fb, stretch, e, lambda, breaks, candidate);
}

}    // namespace fastpair
}    // namespace pericrack
