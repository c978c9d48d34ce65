#include "fastpair/grid_kernel.h"

#include "pmb/pmb.h"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstring>

#if defined(__x86_64__) || defined(_M_X64)
#define PERICRACK_X86 1
#include <immintrin.h>
#else
#define PERICRACK_X86 0
#endif

namespace pericrack {
namespace fastpair {

bool grid_kernels_available()
{
#if PERICRACK_X86
  return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl");
#else
  return false;
#endif
}

void split_threshold(double s, float &hi, float &lo)
{
  if (!(std::fabs(s) <= static_cast<double>(FLT_MAX))) {    // beyond float (DBL_MAX: no bonds), NaN
    hi = s > 0.0 ? INFINITY : -INFINITY;
    lo = 0.0f;
    return;
  }
  hi = static_cast<float>(s);
  lo = static_cast<float>(s - static_cast<double>(hi));
}

#if PERICRACK_X86
// (GCC 12 warns about its own _mm512_reduce_* helpers, which start from an undefined vector)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
namespace {

// the slot bytes of sites g .. g + 7, those at or after gend cleared
inline uint64_t slot_bytes8(const uint8_t *sl, int g, int gend)
{
  uint64_t bytes;
  std::memcpy(&bytes, sl + g, sizeof bytes);
  if (gend - g < 8) bytes &= (uint64_t(1) << (8 * (gend - g))) - 1;
  return bytes;
}

// A pass's break candidates, kept without a call in the kernels' loops (a call there makes the
// compiler keep the vector registers on the stack): per vector that has any, its first site
// shifted by 16 and the lanes' mask; pushed out as d * gn + site after the pass, in site order.
class Hits {
 public:
  explicit Hits(int most) : h_(static_cast<size_t>(most) + 1) {}    // most vectors per pass
  uint64_t *begin() { return h_.data(); }
  void push(long base, const uint64_t *end, std::vector<long> &breaks) const
  {
    for (const uint64_t *p = h_.data(); p < end; p++)
      for (unsigned mk = static_cast<unsigned>(*p & 0xFFFF); mk; mk &= mk - 1)
        breaks.push_back(base + static_cast<long>(*p >> 16) + __builtin_ctz(mk));
  }

 private:
  std::vector<uint64_t> h_;
};

// The r0 table of direction d for the kernel block starting at site g0: its values, its classes in
// use, and whether they fit the permute registers (at most 32, and no gathers asked for).
struct Table {
  const double *t;
  int ncls;
  bool small;
};
inline Table table_of(const GridArgs &a, int d, int g0)
{
  const size_t tb = static_cast<size_t>(d) * a.tab_blocks + (a.tab_block > 0 ? static_cast<size_t>(g0 / a.tab_block) : 0);
  const int n = a.ncls ? a.ncls[tb] : G_NCLS;
  return {a.tab + 2 * G_NCLS * tb, n, !a.gather && n <= 32};
}

// Double precision, 8 sites at a time: the bond between site g and g + off in the floating-point
// operations of peri/pmb (pmb/pmb.h: the two halves of a bond see negated differences,
// so the same r, stretch and force factor bit for bit), applied with masked vector updates. Sites
// g and g + off of one vector may overlap for small offsets; each update is a separate
// load-modify-store in program order, so that only changes the order of a sum. The sites are
// taken in blocks (all directions of a block, then the next): a block and its upper ends stay in
// the core's cache while the directions pass over it.
//
// One direction d over the sites g0 .. gend of a block, its r0 table t: the bonds' forces and
// statistic into the site arrays, the energy and virial into sums (EV), the break candidates
// after hp; returns the end of the candidates. SMALL: the table's classes are looked up by
// permutes of four registers (at most 32 of them), else by gathers. EV: the energy and virial
// sums are wanted; UNI: one threshold for every site (GridArgs::s0_uniform).
template <bool SMALL, bool EV, bool UNI>
__attribute__((target("avx512f,avx512vl"))) uint64_t *double_row(const GridArgs &a, int g0, int gend, int d,
                                                                 const double *t, __m512d (&sums)[7],
                                                                 uint64_t *__restrict hp)
{
  const int off = a.goff[d];
  const __m512d zero = _mm512_setzero_pd(), one = _mm512_set1_pd(1.0), half = _mm512_set1_pd(0.5);
  const __m512i signbit = _mm512_set1_epi64(static_cast<long long>(0x8000000000000000ULL));
  const __m512i absmask = _mm512_set1_epi64(0x7FFFFFFFFFFFFFFFLL);
  const __m512i vlo = _mm512_set1_epi64(G_LO), vhi = _mm512_set1_epi64(G_HI), vcls = _mm512_set1_epi64(G_CLS);
  const __m512d eps = _mm512_set1_pd(pmb::DR_ROUNDOFF);
  const __m512d vs00 = _mm512_set1_pd(a.s00), valpha = _mm512_set1_pd(a.alpha), vvf = _mm512_set1_pd(a.vf);
  const __m512i bit16 = _mm512_set1_epi64(16);
  const __m512d vuni = _mm512_set1_pd(a.s0_value);
  __m512d esum = sums[0], v0 = sums[1], v1 = sums[2], v2 = sums[3], v3 = sums[4], v4 = sums[5], v5 = sums[6];
  double *__restrict fx = a.fx, *__restrict fy = a.fy, *__restrict fz = a.fz, *__restrict sm = a.smax;
  const double *__restrict x = a.x, *__restrict y = a.y, *__restrict z = a.z, *__restrict s0 = a.s0;
  const uint8_t *sl = a.slot + static_cast<size_t>(d) * a.gn;
  __m512d tr[4], tk[4];
  if (SMALL)
    for (int q = 0; q < 4; q++) {
      tr[q] = _mm512_loadu_pd(t + 8 * q);
      tk[q] = _mm512_loadu_pd(t + G_NCLS + 8 * q);
    }
  for (int g = g0; g < gend; g += 8) {
    const uint64_t bytes = slot_bytes8(sl, g, gend);
    if (bytes == 0) continue;
    const __m512i s = _mm512_cvtepu8_epi64(_mm_cvtsi64_si128(static_cast<long long>(bytes)));
    const __mmask8 mlo = _mm512_test_epi64_mask(s, vlo), mhi = _mm512_test_epi64_mask(s, vhi);
    const __mmask8 m = mlo | mhi;
    if (!m) continue;
    const __m512i cls = _mm512_and_si512(s, vcls);
    __m512d r0, ks;
    if (SMALL) {
      const __mmask8 upper = _mm512_test_epi64_mask(cls, bit16);
      r0 = _mm512_mask_mov_pd(_mm512_permutex2var_pd(tr[0], cls, tr[1]), upper,
                              _mm512_permutex2var_pd(tr[2], cls, tr[3]));
      ks = _mm512_mask_mov_pd(_mm512_permutex2var_pd(tk[0], cls, tk[1]), upper,
                              _mm512_permutex2var_pd(tk[2], cls, tk[3]));
    } else {
      r0 = _mm512_mask_i64gather_pd(one, m, cls, t, 8);
      ks = _mm512_mask_i64gather_pd(zero, m, cls, t + G_NCLS, 8);
    }
    const __m512d dx = _mm512_sub_pd(_mm512_loadu_pd(x + g), _mm512_loadu_pd(x + g + off));
    const __m512d dy = _mm512_sub_pd(_mm512_loadu_pd(y + g), _mm512_loadu_pd(y + g + off));
    const __m512d dz = _mm512_sub_pd(_mm512_loadu_pd(z + g), _mm512_loadu_pd(z + g + off));
    const __m512d rsq = _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(dx, dx), _mm512_mul_pd(dy, dy)),
                                      _mm512_mul_pd(dz, dz));
    // pmb::bond: r, the guarded extension, stretch, rk and -(rk / r) (0 at r = 0)
    const __m512d r = _mm512_sqrt_pd(rsq);
    __m512d dr = _mm512_sub_pd(r, r0);
    const __m512d adr = _mm512_castsi512_pd(_mm512_and_si512(_mm512_castpd_si512(dr), absmask));
    dr = _mm512_mask_mov_pd(dr, _mm512_cmp_pd_mask(adr, eps, _CMP_LT_OQ), zero);
    const __m512d stretch = _mm512_div_pd(dr, r0);
    const __m512d rk = _mm512_mul_pd(ks, stretch);
    const __mmask8 rpos = _mm512_cmp_pd_mask(r, zero, _CMP_GT_OQ);
    const __m512d q = _mm512_div_pd(rk, _mm512_mask_mov_pd(one, rpos, r));
    const __m512d fb = _mm512_castsi512_pd(_mm512_maskz_xor_epi64(rpos, _mm512_castpd_si512(q), signbit));
    const __m512d ddx = _mm512_mul_pd(dx, fb), ddy = _mm512_mul_pd(dy, fb), ddz = _mm512_mul_pd(dz, fb);
    // the lower end: + (x_lo - x_hi) fbond; the upper end: + (x_hi - x_lo) fbond = - ddx
    __m512d o = _mm512_loadu_pd(fx + g);
    _mm512_storeu_pd(fx + g, _mm512_mask_add_pd(o, mlo, o, ddx));
    o = _mm512_loadu_pd(fy + g);
    _mm512_storeu_pd(fy + g, _mm512_mask_add_pd(o, mlo, o, ddy));
    o = _mm512_loadu_pd(fz + g);
    _mm512_storeu_pd(fz + g, _mm512_mask_add_pd(o, mlo, o, ddz));
    o = _mm512_loadu_pd(fx + g + off);
    _mm512_storeu_pd(fx + g + off, _mm512_mask_sub_pd(o, mhi, o, ddx));
    o = _mm512_loadu_pd(fy + g + off);
    _mm512_storeu_pd(fy + g + off, _mm512_mask_sub_pd(o, mhi, o, ddy));
    o = _mm512_loadu_pd(fz + g + off);
    _mm512_storeu_pd(fz + g + off, _mm512_mask_sub_pd(o, mhi, o, ddz));
    // the threshold statistic of the next step: max over the bonds intact now, at each local end
    // (alpha = 0: s00 - 0 * stretch = s00, the stretch of a bond being finite)
    const __m512d cand = _mm512_sub_pd(vs00, _mm512_mul_pd(valpha, stretch));
    o = _mm512_loadu_pd(sm + g);
    _mm512_storeu_pd(sm + g, _mm512_mask_max_pd(o, mlo, o, cand));
    o = _mm512_loadu_pd(sm + g + off);
    _mm512_storeu_pd(sm + g + off, _mm512_mask_max_pd(o, mhi, o, cand));
    // breaking against the thresholds of this step at both ends
    const __m512d mn = UNI ? vuni : _mm512_min_pd(_mm512_loadu_pd(s0 + g), _mm512_loadu_pd(s0 + g + off));
    const unsigned mk = _mm512_mask_cmp_pd_mask(m, stretch, mn, _CMP_GT_OQ);
    *hp = (static_cast<uint64_t>(g) << 16) | mk;
    hp += mk != 0;
    if (EV) {
      // per local half, as peri/pmb tallies it: energy pmb::half_bond_energy, virial with
      // fpair = 0.5 fbond vfrac (both halves alike: the products of two differences agree)
      const __m512d e = _mm512_mul_pd(half, _mm512_mul_pd(_mm512_mul_pd(half, rk), dr));
      esum = _mm512_mask_add_pd(esum, mlo, esum, e);
      esum = _mm512_mask_add_pd(esum, mhi, esum, e);
      const __m512d fp = _mm512_mul_pd(_mm512_mul_pd(half, fb), vvf);
      const __m512d w[6] = {_mm512_mul_pd(_mm512_mul_pd(dx, dx), fp), _mm512_mul_pd(_mm512_mul_pd(dy, dy), fp),
                            _mm512_mul_pd(_mm512_mul_pd(dz, dz), fp), _mm512_mul_pd(_mm512_mul_pd(dx, dy), fp),
                            _mm512_mul_pd(_mm512_mul_pd(dx, dz), fp), _mm512_mul_pd(_mm512_mul_pd(dy, dz), fp)};
      __m512d *acc[6] = {&v0, &v1, &v2, &v3, &v4, &v5};
      for (int c = 0; c < 6; c++) {
        *acc[c] = _mm512_mask_add_pd(*acc[c], mlo, *acc[c], w[c]);
        *acc[c] = _mm512_mask_add_pd(*acc[c], mhi, *acc[c], w[c]);
      }
    }
  }
  if (EV) {
    sums[0] = esum, sums[1] = v0, sums[2] = v1, sums[3] = v2, sums[4] = v3, sums[5] = v4, sums[6] = v5;
  }
  return hp;
}

// The double kernel: the blocks of sites, and in each every direction (double_row), with the
// permute lookup where the direction's table in the block allows it (table_of).
template <bool EV, bool UNI>
__attribute__((target("avx512f,avx512vl"))) void kernel_double(GridArgs &a, std::vector<long> &breaks)
{
  const int gn = a.gn;
  __m512d acc[7];
  for (__m512d &v : acc) v = _mm512_setzero_pd();
  const int B = std::max(8, a.block / 8 * 8);
  Hits hits((std::min(B, gn) + 7) / 8);
  for (int g0 = 0; g0 < gn; g0 += B) {
    for (int d = 0; d < a.ndir; d++) {
      const int gend = std::min(g0 + B, gn - a.goff[d]);    // no bond starts at or after gn - off
      if (gend <= g0) continue;
      const Table tab = table_of(a, d, g0);
      uint64_t *hp = (tab.small ? double_row<true, EV, UNI> : double_row<false, EV, UNI>)(a, g0, gend, d, tab.t, acc,
                                                                                           hits.begin());
      hits.push(static_cast<long>(d) * gn, hp, breaks);
    }
  }
  a.esum = a.eng ? _mm512_reduce_add_pd(acc[0]) : 0.0;
  for (int c = 0; c < 6; c++) a.vsum[c] = a.vir ? _mm512_reduce_add_pd(acc[1 + c]) : 0.0;
}

// 16 doubles (two vectors) into 16 floats
__attribute__((target("avx512f"))) inline __m512 to_float16(__m512d lo, __m512d hi)
{
  return _mm512_shuffle_f32x4(_mm512_castps256_ps512(_mm512_cvtpd_ps(lo)),
                              _mm512_castps256_ps512(_mm512_cvtpd_ps(hi)), 0x44);
}
__attribute__((target("avx512f"))) inline __m512d lower8(__m512 v)
{
  return _mm512_cvtps_pd(_mm512_castps512_ps256(v));
}
__attribute__((target("avx512f"))) inline __m512d upper8(__m512 v)
{
  return _mm512_cvtps_pd(_mm256_castpd_ps(_mm512_extractf64x4_pd(_mm512_castps_pd(v), 1)));
}

// += v (as doubles) at p[0..15] where m
__attribute__((target("avx512f"))) inline void add16(double *p, __mmask16 m, __m512 v)
{
  const __mmask8 m0 = static_cast<__mmask8>(m & 0xFF), m1 = static_cast<__mmask8>(m >> 8);
  if (m0) {
    const __m512d o = _mm512_loadu_pd(p);
    _mm512_storeu_pd(p, _mm512_mask_add_pd(o, m0, o, lower8(v)));
  }
  if (m1) {
    const __m512d o = _mm512_loadu_pd(p + 8);
    _mm512_storeu_pd(p + 8, _mm512_mask_add_pd(o, m1, o, upper8(v)));
  }
}

// Mixed and single precision (see grid_kernel.h), 16 sites at a time, in blocks as the double
// kernel: the bond from site g to g + off once, its force added at the local ends (mixed: into the
// double arrays, single: into the float ones).
//
// One direction d over the sites g0 .. gend of a block, f its r0 table in single precision (r0,
// ks, r0^2 and |xi|^2 - r0^2, G_NCLS each): forces and statistic into the site arrays, the break
// candidates after hp; returns their end. SMALL: the classes are looked up by permutes of two
// registers per table (at most 32 of them), else by gathers. SINGLE: eta from the sites'
// single-precision displacements (u_lo - u_hi: the sites' lattice positions differ by xi), else
// from the double positions. UNI: one threshold for every site (GridArgs::s0_uniform), compared
// as the float pair (uhi, ulo) instead of loading the pairs of both ends (the same decisions).
template <bool SMALL, bool SINGLE, bool UNI, bool EV>
__attribute__((target("avx512f,avx512vl"))) uint64_t *f32_row(const GridArgs &a, int g0, int gend, int d,
                                                              const float *f, float uhi, float ulo,
                                                              double (&ev)[7], uint64_t *__restrict hp)
{
  __m512 evs[7];    // EV: this row's energy and virial sums, per lane in single precision
  for (__m512 &v : evs) v = _mm512_setzero_ps();
  const int off = a.goff[d];
  const __m512i vlo = _mm512_set1_epi32(G_LO), vhi = _mm512_set1_epi32(G_HI), vcls = _mm512_set1_epi32(G_CLS);
  const __m512 zero = _mm512_setzero_ps(), onehalf = _mm512_set1_ps(1.5f), half = _mm512_set1_ps(0.5f),
               two = _mm512_set1_ps(2.0f), onef = _mm512_set1_ps(1.0f);
  double *__restrict fx = a.fx, *__restrict fy = a.fy, *__restrict fz = a.fz;
  float *__restrict sfx = a.fxs, *__restrict sfy = a.fys, *__restrict sfz = a.fzs;
  float *__restrict smn = a.smin;
  const double *__restrict x = a.x, *__restrict y = a.y, *__restrict z = a.z;
  const float *__restrict ux = a.ux, *__restrict uy = a.uy, *__restrict uz = a.uz;
  const float *__restrict th = a.thr_hi, *__restrict tl = a.thr_lo;
  const uint8_t *sl = a.slot + static_cast<size_t>(d) * a.gn;
  __m512 tb[4][2];
  if (SMALL)
    for (int q = 0; q < 4; q++) {
      tb[q][0] = _mm512_loadu_ps(f + q * G_NCLS);
      tb[q][1] = _mm512_loadu_ps(f + q * G_NCLS + 16);
    }
  const double *xid = a.xi_d + 3 * d;
  const __m512d xi0 = _mm512_set1_pd(xid[0]), xi1 = _mm512_set1_pd(xid[1]), xi2 = _mm512_set1_pd(xid[2]);
  const __m512 fxi0 = _mm512_set1_ps(static_cast<float>(xid[0])), fxi1 = _mm512_set1_ps(static_cast<float>(xid[1])),
               fxi2 = _mm512_set1_ps(static_cast<float>(xid[2]));
  for (int g = g0; g < gend; g += 16) {
    uint64_t b0, b1;
    std::memcpy(&b0, sl + g, 8);
    std::memcpy(&b1, sl + g + 8, 8);
    if ((b0 | b1) == 0) continue;
    const __m512i s = _mm512_cvtepu8_epi32(_mm_set_epi64x(static_cast<long long>(b1), static_cast<long long>(b0)));
    const __mmask16 tail = gend - g >= 16 ? 0xFFFF : static_cast<__mmask16>((1u << (gend - g)) - 1);
    const __mmask16 mlo = _mm512_mask_test_epi32_mask(tail, s, vlo), mhi = _mm512_mask_test_epi32_mask(tail, s, vhi);
    const __mmask16 m = mlo | mhi;
    if (!m) continue;
    const __m512i cls = _mm512_and_si512(s, vcls);
    __m512 r0, ks, r0sq, c0;
    if (SMALL) {
      r0 = _mm512_permutex2var_ps(tb[0][0], cls, tb[0][1]);
      ks = _mm512_permutex2var_ps(tb[1][0], cls, tb[1][1]);
      r0sq = _mm512_permutex2var_ps(tb[2][0], cls, tb[2][1]);
      c0 = _mm512_permutex2var_ps(tb[3][0], cls, tb[3][1]);
    } else {
      r0 = _mm512_mask_i32gather_ps(onef, m, cls, f, 4);
      ks = _mm512_mask_i32gather_ps(zero, m, cls, f + G_NCLS, 4);
      r0sq = _mm512_mask_i32gather_ps(onef, m, cls, f + 2 * G_NCLS, 4);
      c0 = _mm512_mask_i32gather_ps(zero, m, cls, f + 3 * G_NCLS, 4);
    }
    // eta = (x_lo - x_hi) - xi: single, u_lo - u_hi; mixed, in double, then rounded
    __m512 ex, ey, ez;
    if constexpr (SINGLE) {
      ex = _mm512_sub_ps(_mm512_loadu_ps(ux + g), _mm512_loadu_ps(ux + g + off));
      ey = _mm512_sub_ps(_mm512_loadu_ps(uy + g), _mm512_loadu_ps(uy + g + off));
      ez = _mm512_sub_ps(_mm512_loadu_ps(uz + g), _mm512_loadu_ps(uz + g + off));
    } else {
      ex = to_float16(_mm512_sub_pd(_mm512_sub_pd(_mm512_loadu_pd(x + g), _mm512_loadu_pd(x + g + off)), xi0),
                      _mm512_sub_pd(_mm512_sub_pd(_mm512_loadu_pd(x + g + 8), _mm512_loadu_pd(x + g + off + 8)), xi0));
      ey = to_float16(_mm512_sub_pd(_mm512_sub_pd(_mm512_loadu_pd(y + g), _mm512_loadu_pd(y + g + off)), xi1),
                      _mm512_sub_pd(_mm512_sub_pd(_mm512_loadu_pd(y + g + 8), _mm512_loadu_pd(y + g + off + 8)), xi1));
      ez = to_float16(_mm512_sub_pd(_mm512_sub_pd(_mm512_loadu_pd(z + g), _mm512_loadu_pd(z + g + off)), xi2),
                      _mm512_sub_pd(_mm512_sub_pd(_mm512_loadu_pd(z + g + 8), _mm512_loadu_pd(z + g + off + 8)), xi2));
    }
    // r^2 - r0^2 = eta . (2 xi + eta) + |xi|^2 - r0^2, without cancellation
    __m512 q = _mm512_fmadd_ps(ex, _mm512_fmadd_ps(two, fxi0, ex), c0);
    q = _mm512_fmadd_ps(ey, _mm512_fmadd_ps(two, fxi1, ey), q);
    q = _mm512_fmadd_ps(ez, _mm512_fmadd_ps(two, fxi2, ez), q);
    const __m512 rsq = _mm512_add_ps(r0sq, q);
    const __mmask16 rpos = _mm512_cmp_ps_mask(rsq, zero, _CMP_GT_OQ);
    __m512 w = _mm512_rsqrt14_ps(rsq);    // 1/r, then one Newton step
    w = _mm512_mul_ps(w, _mm512_fnmadd_ps(_mm512_mul_ps(half, rsq), _mm512_mul_ps(w, w), onehalf));
    const __m512 r = _mm512_mul_ps(rsq, w);
    const __m512 den = _mm512_mul_ps(_mm512_add_ps(r, r0), r0);
    __m512 v = _mm512_rcp14_ps(den);    // 1/((r + r0) r0), then one Newton step
    v = _mm512_mul_ps(v, _mm512_fnmadd_ps(den, v, two));
    const __m512 st = _mm512_mul_ps(q, v);
    // -(rk / r) with rk = ks * stretch; 0 at r = 0
    const __m512 fb = _mm512_maskz_sub_ps(rpos, zero, _mm512_mul_ps(_mm512_mul_ps(ks, st), w));
    const __m512 ddx = _mm512_mul_ps(_mm512_add_ps(fxi0, ex), fb), ddy = _mm512_mul_ps(_mm512_add_ps(fxi1, ey), fb),
                 ddz = _mm512_mul_ps(_mm512_add_ps(fxi2, ez), fb);
    // the lower end: + (x_lo - x_hi) fbond; the upper end: the negated force
    if constexpr (SINGLE) {
      float *const to[3] = {sfx, sfy, sfz};
      const __m512 dd[3] = {ddx, ddy, ddz};
      for (int c = 0; c < 3; c++) {
        __m512 o = _mm512_loadu_ps(to[c] + g);
        _mm512_storeu_ps(to[c] + g, _mm512_mask_add_ps(o, mlo, o, dd[c]));
        o = _mm512_loadu_ps(to[c] + g + off);
        _mm512_storeu_ps(to[c] + g + off, _mm512_mask_sub_ps(o, mhi, o, dd[c]));
      }
    } else {
      add16(fx + g, mlo, ddx);
      add16(fy + g, mlo, ddy);
      add16(fz + g, mlo, ddz);
      add16(fx + g + off, mhi, _mm512_sub_ps(zero, ddx));
      add16(fy + g + off, mhi, _mm512_sub_ps(zero, ddy));
      add16(fz + g + off, mhi, _mm512_sub_ps(zero, ddz));
    }
    __m512 o = _mm512_loadu_ps(smn + g);
    _mm512_storeu_ps(smn + g, _mm512_mask_min_ps(o, mlo, o, st));
    o = _mm512_loadu_ps(smn + g + off);
    _mm512_storeu_ps(smn + g + off, _mm512_mask_min_ps(o, mhi, o, st));
    // stretch > hi + lo at either end, exactly: st - hi is exact where it decides (Sterbenz)
    unsigned mk;
    if constexpr (UNI) {
      mk = _mm512_mask_cmp_ps_mask(m, _mm512_sub_ps(st, _mm512_set1_ps(uhi)), _mm512_set1_ps(ulo), _CMP_GT_OQ);
    } else {
      const __mmask16 b_lo = _mm512_mask_cmp_ps_mask(m, _mm512_sub_ps(st, _mm512_loadu_ps(th + g)),
                                                     _mm512_loadu_ps(tl + g), _CMP_GT_OQ);
      const __mmask16 b_hi = _mm512_mask_cmp_ps_mask(m, _mm512_sub_ps(st, _mm512_loadu_ps(th + g + off)),
                                                     _mm512_loadu_ps(tl + g + off), _CMP_GT_OQ);
      mk = b_lo | b_hi;
    }
    *hp = (static_cast<uint64_t>(g) << 16) | mk;
    hp += mk != 0;
    if constexpr (EV) {
      // per local half, as the double kernel: energy k s^2 r0 / 4, virial (xi + eta) (x) the
      // force times vfrac / 2
      const __m512 e = _mm512_mul_ps(_mm512_set1_ps(0.25f), _mm512_mul_ps(_mm512_mul_ps(ks, st), _mm512_mul_ps(st, r0)));
      const __m512 hv = _mm512_set1_ps(static_cast<float>(0.5 * a.vf));
      const __m512 bx = _mm512_add_ps(fxi0, ex), by = _mm512_add_ps(fxi1, ey), bz = _mm512_add_ps(fxi2, ez);
      const __m512 w[7] = {e,
                           _mm512_mul_ps(_mm512_mul_ps(bx, ddx), hv), _mm512_mul_ps(_mm512_mul_ps(by, ddy), hv),
                           _mm512_mul_ps(_mm512_mul_ps(bz, ddz), hv), _mm512_mul_ps(_mm512_mul_ps(bx, ddy), hv),
                           _mm512_mul_ps(_mm512_mul_ps(bx, ddz), hv), _mm512_mul_ps(_mm512_mul_ps(by, ddz), hv)};
      for (int c = 0; c < 7; c++) {
        evs[c] = _mm512_mask_add_ps(evs[c], mlo, evs[c], w[c]);
        evs[c] = _mm512_mask_add_ps(evs[c], mhi, evs[c], w[c]);
      }
    }
  }
  if constexpr (EV)
    for (int c = 0; c < 7; c++) {
      alignas(64) float lane[16];
      _mm512_store_ps(lane, evs[c]);
      for (float l : lane) ev[c] += static_cast<double>(l);
    }
  return hp;
}

// The mixed and single kernels: the blocks of sites, and in each every direction (f32_row), its
// table converted to single precision, looked up by permutes where it allows them (table_of).
template <bool SINGLE, bool UNI, bool EV>
__attribute__((target("avx512f,avx512vl"))) void kernel_f32(GridArgs &a, std::vector<long> &breaks)
{
  double ev[7] = {0, 0, 0, 0, 0, 0, 0};    // EV: energy and virial, the rows' sums in double
  const int gn = a.gn;
  float f[4 * G_NCLS];
  std::fill(f, f + 4 * G_NCLS, 1.0f);
  const int B = std::max(16, a.block / 16 * 16);
  Hits hits((std::min(B, gn) + 15) / 16);
  float uhi = 0.0f, ulo = 0.0f;
  if (UNI) split_threshold(a.s0_value, uhi, ulo);
  for (int g0 = 0; g0 < gn; g0 += B) {
    for (int d = 0; d < a.ndir; d++) {
      const int gend = std::min(g0 + B, gn - a.goff[d]);
      if (gend <= g0) continue;
      const Table tab = table_of(a, d, g0);
      const double *t = tab.t, *xi = a.xi_d + 3 * d;
      const double xx = xi[0] * xi[0] + xi[1] * xi[1] + xi[2] * xi[2];
      for (int c = 0; c < tab.ncls; c++) {
        f[c] = static_cast<float>(t[c]);
        f[G_NCLS + c] = static_cast<float>(t[G_NCLS + c]);
        f[2 * G_NCLS + c] = static_cast<float>(t[c] * t[c]);
        f[3 * G_NCLS + c] = static_cast<float>(xx - t[c] * t[c]);
      }
      uint64_t *hp = (tab.small ? f32_row<true, SINGLE, UNI, EV> : f32_row<false, SINGLE, UNI, EV>)(
          a, g0, gend, d, f, uhi, ulo, ev, hits.begin());
      hits.push(static_cast<long>(d) * gn, hp, breaks);
    }
  }
  a.esum = EV && a.eng ? ev[0] : 0.0;
  for (int c = 0; c < 6; c++) a.vsum[c] = EV && a.vir ? ev[1 + c] : 0.0;
}

// 8 site pairs at a time, the products and sums of the scalar test in double
__attribute__((target("avx512f,avx512vl"))) void contact_sites_avx512(const double *x, const double *y,
                                                                      const double *z, int gn, int off,
                                                                      double reach, std::vector<int> &sites)
{
  const __m512d vr = _mm512_set1_pd(reach);
  const int end = gn - off;
  for (int g = 0; g < end; g += 8) {
    const __mmask8 m = end - g >= 8 ? 0xFF : static_cast<__mmask8>((1u << (end - g)) - 1);
    const __m512d dx = _mm512_sub_pd(_mm512_maskz_loadu_pd(m, x + g), _mm512_maskz_loadu_pd(m, x + g + off));
    const __m512d dy = _mm512_sub_pd(_mm512_maskz_loadu_pd(m, y + g), _mm512_maskz_loadu_pd(m, y + g + off));
    const __m512d dz = _mm512_sub_pd(_mm512_maskz_loadu_pd(m, z + g), _mm512_maskz_loadu_pd(m, z + g + off));
    const __m512d rsq = _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(dx, dx), _mm512_mul_pd(dy, dy)),
                                      _mm512_mul_pd(dz, dz));
    for (unsigned hit = _mm512_mask_cmp_pd_mask(m, rsq, vr, _CMP_NGE_UQ); hit; hit &= hit - 1)
      sites.push_back(g + __builtin_ctz(hit));
  }
}

}    // namespace
#pragma GCC diagnostic pop
#endif    // PERICRACK_X86

void grid_contact_sites(const double *x, const double *y, const double *z, int gn, int off, double reach,
                        std::vector<int> &sites)
{
#if PERICRACK_X86
  if (grid_kernels_available()) return contact_sites_avx512(x, y, z, gn, off, reach, sites);
#endif
  for (int g = 0; g + off < gn; g++) {
    const double dx = x[g] - x[g + off], dy = y[g] - y[g + off], dz = z[g] - z[g + off];
    if (!(dx * dx + dy * dy + dz * dz >= reach)) sites.push_back(g);
  }
}

void grid_forces_double(GridArgs &a, std::vector<long> &breaks)
{
#if PERICRACK_X86
  using Kernel = void (*)(GridArgs &, std::vector<long> &);
  // [EV][UNI]
  static const Kernel k[2][2] = {{kernel_double<false, false>, kernel_double<false, true>},
                                 {kernel_double<true, false>, kernel_double<true, true>}};
  k[a.eng || a.vir][a.s0_uniform](a, breaks);
#else
  (void) a;
  (void) breaks;
#endif
}

void grid_forces_mixed(GridArgs &a, std::vector<long> &breaks)
{
#if PERICRACK_X86
  (a.s0_uniform ? kernel_f32<false, true, false> : kernel_f32<false, false, false>)(a, breaks);
#else
  (void) a;
  (void) breaks;
#endif
}

void grid_forces_single(GridArgs &a, std::vector<long> &breaks)
{
#if PERICRACK_X86
  using Kernel = void (*)(GridArgs &, std::vector<long> &);
  // [EV][UNI]
  static const Kernel k[2][2] = {{kernel_f32<true, false, false>, kernel_f32<true, true, false>},
                                 {kernel_f32<true, false, true>, kernel_f32<true, true, true>}};
  k[a.eng || a.vir][a.s0_uniform](a, breaks);
#else
  (void) a;
  (void) breaks;
#endif
}

}    // namespace fastpair
}    // namespace pericrack
