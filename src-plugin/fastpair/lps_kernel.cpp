#include "fastpair/lps_kernel.h"

#include "lps/lps.h"
#include "pmb/pmb.h"

#include <cmath>

// cloned for AVX-512 and AVX2 next to the baseline, picked at load time (x86-64)
#if defined(__x86_64__) || defined(_M_X64)
#define PERICRACK_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))
#else
#define PERICRACK_CLONES
#endif

namespace pericrack {
namespace fastpair {

namespace {

// the bond vector of slot s: gathered (GATHER) or given
template <bool GATHER>
inline __attribute__((always_inline)) void bond_vector(const LpsRow &b, int s, double &x, double &y, double &z)
{
  if (GATHER) {
    const double *xj = b.xf + 3 * static_cast<long>(b.j[s]);
    x = b.xi[0] - xj[0];
    y = b.xi[1] - xj[1];
    z = b.xi[2] - xj[2];
  } else {
    x = b.dx[s];
    y = b.dy[s];
    z = b.dz[s];
  }
}

template <bool GATHER, bool UNI>
inline __attribute__((always_inline)) void dilatation_body(const LpsRow &b, double *__restrict term)
{
  const int *__restrict j = b.j;
  const double *__restrict r0 = b.r0, *__restrict om = b.omega, *__restrict vf = b.vfrac;
  const double *__restrict dl = b.delta_of_type;
  const int *__restrict type = b.type;
  const double half_lc = b.half_lc, vf1 = b.vfrac1, d1 = b.delta1;
#pragma omp simd
  for (int s = 0; s < b.n; s++) {
    double x, y, z;
    bond_vector<GATHER>(b, s, x, y, z);
    const double r = std::sqrt(x * x + y * y + z * z);
    const double e = pmb::extension(r, r0[s]);
    const double lam = pmb::horizon_scale(r0[s], UNI ? d1 : dl[type[j[s]]], half_lc);
    term[s] = lps::dilatation_term(om[s], r0[s], e, UNI ? vf1 : vf[j[s]], lam);
  }
}

template <bool GATHER, bool UNI>
inline __attribute__((always_inline)) void force_body(const LpsRow &b, double *__restrict fb,
                                                      double *__restrict stretch, double *__restrict eo,
                                                      double *__restrict lo, double *__restrict dxo,
                                                      double *__restrict dyo, double *__restrict dzo)
{
  const int *__restrict j = b.j;
  const double *__restrict r0 = b.r0, *__restrict om = b.omega, *__restrict vf = b.vfrac;
  const double *__restrict dl = b.delta_of_type, *__restrict th = b.theta, *__restrict m = b.m;
  const int *__restrict type = b.type;
  const double half_lc = b.half_lc, th_i = b.theta_i, m_i = b.m_i, bulk = b.bulk, shear = b.shear;
  const double vf1 = b.vfrac1, d1 = b.delta1;
#pragma omp simd
  for (int s = 0; s < b.n; s++) {
    const int k = j[s];
    double x, y, z;
    bond_vector<GATHER>(b, s, x, y, z);
    const double r = std::sqrt(x * x + y * y + z * z);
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
    if (GATHER) {
      dxo[s] = x;
      dyo[s] = y;
      dzo[s] = z;
    }
  }
}

}    // namespace

PERICRACK_CLONES
void lps_dilatation_terms(const LpsRow &b, double *term)
{
  if (b.xf && b.uniform) dilatation_body<true, true>(b, term);
  else if (b.xf) dilatation_body<true, false>(b, term);
  else if (b.uniform) dilatation_body<false, true>(b, term);
  else dilatation_body<false, false>(b, term);
}

PERICRACK_CLONES
void lps_force_terms(const LpsRow &b, double *fb, double *stretch, double *e, double *lambda, double *dxo,
                     double *dyo, double *dzo)
{
  if (b.xf && b.uniform) force_body<true, true>(b, fb, stretch, e, lambda, dxo, dyo, dzo);
  else if (b.xf) force_body<true, false>(b, fb, stretch, e, lambda, dxo, dyo, dzo);
  else if (b.uniform) force_body<false, true>(b, fb, stretch, e, lambda, dxo, dyo, dzo);
  else force_body<false, false>(b, fb, stretch, e, lambda, dxo, dyo, dzo);
}

}    // namespace fastpair
}    // namespace pericrack
