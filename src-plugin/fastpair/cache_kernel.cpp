#include "fastpair/cache_kernel.h"
#include "fastpair/clones.h"

#include "pmb/pmb.h"

#include <cmath>

namespace pericrack {
namespace fastpair {

namespace {

template <bool ONE>
inline __attribute__((always_inline)) void cache_body(const CacheBonds &b)
{
  const int n = b.n;
  const double *__restrict dx = b.dx, *__restrict dy = b.dy, *__restrict dz = b.dz, *__restrict r0 = b.r0;
  const double *__restrict vfj = b.vfj, *__restrict kk = b.kk, *__restrict delta = b.delta;
  double *__restrict st = b.stretch, *__restrict dro = b.dr, *__restrict rki = b.rki, *__restrict rkj = b.rkj;
  double *__restrict fi = b.fi, *__restrict fj = b.fj;
  const double k1 = b.k1, delta1 = b.delta1, vfi = b.vfi, half_lc = b.half_lc;
#pragma omp simd
  for (int k = 0; k < n; k++) {
    const double K = ONE ? k1 : kk[k];
    const double D = ONE ? delta1 : delta[k];
    const double r = std::sqrt(dx[k] * dx[k] + dy[k] * dy[k] + dz[k] * dz[k]);
    const double dr = pmb::extension(r, r0[k]);
    const double scale = pmb::horizon_scale(r0[k], D, half_lc);
    const double stretch = pmb::stretch(dr, r0[k]);
    const double ri = pmb::force_density((K * vfj[k]) * scale, stretch);
    const double rj = pmb::force_density((K * vfi) * scale, stretch);
    fi[k] = pmb::force_factor(ri, r);
    fj[k] = pmb::force_factor(rj, r);
    st[k] = stretch;
    dro[k] = dr;
    rki[k] = ri;
    rkj[k] = rj;
  }
}

PERICRACK_CLONES void cache_one(const CacheBonds &b) { cache_body<true>(b); }
PERICRACK_CLONES void cache_any(const CacheBonds &b) { cache_body<false>(b); }

}    // namespace

void cache_bonds(const CacheBonds &b, bool one_type)
{
  if (one_type) cache_one(b);
  else cache_any(b);
}

PERICRACK_CLONES void cache_bonds_uniform(int n, const double *__restrict dx, const double *__restrict dy,
                                          const double *__restrict dz, const double *__restrict r0, double kv,
                                          double delta, double half_lc, double *__restrict fb,
                                          double *__restrict stretch, double *__restrict rk,
                                          double *__restrict dr)
{
#pragma omp simd
  for (int k = 0; k < n; k++) {
    const double r = std::sqrt(dx[k] * dx[k] + dy[k] * dy[k] + dz[k] * dz[k]);
    const double e = pmb::extension(r, r0[k]);
    const double s = pmb::stretch(e, r0[k]);
    const double q = pmb::force_density(kv * pmb::horizon_scale(r0[k], delta, half_lc), s);
    fb[k] = pmb::force_factor(q, r);
    stretch[k] = s;
    rk[k] = q;
    dr[k] = e;
  }
}

}    // namespace fastpair
}    // namespace pericrack
