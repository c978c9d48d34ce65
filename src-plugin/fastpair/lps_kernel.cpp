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

PERICRACK_CLONES
void lps_bond_vectors(int n, const int *__restrict j, const double *__restrict xf, const double *xi,
                      double *__restrict dx, double *__restrict dy, double *__restrict dz)
{
  const double x = xi[0], y = xi[1], z = xi[2];
#pragma omp simd
  for (int s = 0; s < n; s++) {
    const double *xj = xf + 3 * static_cast<long>(j[s]);
    dx[s] = x - xj[0];
    dy[s] = y - xj[1];
    dz[s] = z - xj[2];
  }
}

PERICRACK_CLONES
void lps_dilatation_terms(const LpsRow &b, double *__restrict term)
{
  const int *__restrict j = b.j;
  const double *__restrict dx = b.dx, *__restrict dy = b.dy, *__restrict dz = b.dz;
  const double *__restrict r0 = b.r0, *__restrict om = b.omega, *__restrict vf = b.vfrac;
  const double *__restrict dl = b.delta_of_type;
  const int *__restrict type = b.type;
  const double half_lc = b.half_lc;
#pragma omp simd
  for (int s = 0; s < b.n; s++) {
    const int k = j[s];
    const double r = std::sqrt(dx[s] * dx[s] + dy[s] * dy[s] + dz[s] * dz[s]);
    const double e = pmb::extension(r, r0[s]);
    const double lam = pmb::horizon_scale(r0[s], dl[type[k]], half_lc);
    term[s] = lps::dilatation_term(om[s], r0[s], e, vf[k], lam);
  }
}

PERICRACK_CLONES
void lps_force_terms(const LpsRow &b, double *__restrict fb, double *__restrict stretch, double *__restrict eo,
                     double *__restrict lo)
{
  const int *__restrict j = b.j;
  const double *__restrict dx = b.dx, *__restrict dy = b.dy, *__restrict dz = b.dz;
  const double *__restrict r0 = b.r0, *__restrict om = b.omega, *__restrict vf = b.vfrac;
  const double *__restrict dl = b.delta_of_type, *__restrict th = b.theta, *__restrict m = b.m;
  const int *__restrict type = b.type;
  const double half_lc = b.half_lc, th_i = b.theta_i, m_i = b.m_i, bulk = b.bulk, shear = b.shear;
#pragma omp simd
  for (int s = 0; s < b.n; s++) {
    const int k = j[s];
    const double r = std::sqrt(dx[s] * dx[s] + dy[s] * dy[s] + dz[s] * dz[s]);
    const double e = pmb::extension(r, r0[s]);
    const double lam = pmb::horizon_scale(r0[s], dl[type[k]], half_lc);
    const double rk = lps::force_density(lps::dilatational_coefficient(bulk, shear, vf[k], lam),
                                         lps::deviatoric_coefficient(shear, vf[k], lam), om[s], r0[s], e, th_i, m_i,
                                         th[k], m[k]);
    fb[s] = pmb::force_factor(rk, r);
    stretch[s] = pmb::stretch(e, r0[s]);
    eo[s] = e;
    lo[s] = lam;
  }
}

}    // namespace fastpair
}    // namespace pericrack
