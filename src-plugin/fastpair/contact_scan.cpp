#include "fastpair/contact_scan.h"

#include "fastpair/grid_kernel.h"

#if defined(__x86_64__) || defined(_M_X64)
#define PERICRACK_X86 1
#include <immintrin.h>
#else
#define PERICRACK_X86 0
#endif

namespace pericrack {
namespace fastpair {

namespace {

void scan_scalar(const ContactCandidates &c, std::vector<int> &hits)
{
  for (int ii = 0; ii < c.n; ii++) {
    const double *xi = c.x + 3 * static_cast<long>(c.atom[ii]);
    for (int k = c.off[ii]; k < c.off[ii + 1]; k++) {
      const double *xj = c.x + 3 * static_cast<long>(c.j[k] & c.jmask);
      const double dx = xi[0] - xj[0], dy = xi[1] - xj[1], dz = xi[2] - xj[2];
      const double rsq = dx * dx + dy * dy + dz * dz;
      if (!(rsq >= c.reach[k])) hits.push_back(k);
    }
  }
}

#if PERICRACK_X86
// (GCC 12 warns about its own _mm512_cvtps_pd, which starts from an undefined vector)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
// 8 candidates at a time: the partners' coordinates gathered, the same products and sums as the
// scalar test in double, the reach widened exactly to double; "not >=" keeps NaN as the scalar test
__attribute__((target("avx512f,avx512vl"))) void scan_avx512(const ContactCandidates &c, std::vector<int> &hits)
{
  const __m256i jm = _mm256_set1_epi32(c.jmask);
  for (int ii = 0; ii < c.n; ii++) {
    const double *xi = c.x + 3 * static_cast<long>(c.atom[ii]);
    const __m512d x0 = _mm512_set1_pd(xi[0]), y0 = _mm512_set1_pd(xi[1]), z0 = _mm512_set1_pd(xi[2]);
    const int end = c.off[ii + 1];
    for (int k = c.off[ii]; k < end; k += 8) {
      const __mmask8 m = end - k >= 8 ? 0xFF : static_cast<__mmask8>((1u << (end - k)) - 1);
      const __m256i j = _mm256_and_si256(_mm256_maskz_loadu_epi32(m, c.j + k), jm);
      const __m256i j3 = _mm256_add_epi32(j, _mm256_add_epi32(j, j));
      const __m512d zero = _mm512_setzero_pd();
      const __m512d xj = _mm512_mask_i32gather_pd(zero, m, j3, c.x, 8);
      const __m512d yj = _mm512_mask_i32gather_pd(zero, m, j3, c.x + 1, 8);
      const __m512d zj = _mm512_mask_i32gather_pd(zero, m, j3, c.x + 2, 8);
      const __m512d dx = _mm512_sub_pd(x0, xj), dy = _mm512_sub_pd(y0, yj), dz = _mm512_sub_pd(z0, zj);
      const __m512d rsq = _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(dx, dx), _mm512_mul_pd(dy, dy)),
                                        _mm512_mul_pd(dz, dz));
      const __m512d reach = _mm512_cvtps_pd(_mm256_maskz_loadu_ps(m, c.reach + k));
      for (unsigned hit = _mm512_mask_cmp_pd_mask(m, rsq, reach, _CMP_NGE_UQ); hit; hit &= hit - 1)
        hits.push_back(k + __builtin_ctz(hit));
    }
  }
}
#pragma GCC diagnostic pop
#endif

}    // namespace

void contact_scan(const ContactCandidates &c, std::vector<int> &hits)
{
#if PERICRACK_X86
  if (grid_kernels_available() && c.x != nullptr && 3 * c.natoms < (1L << 31)) return scan_avx512(c, hits);
#endif
  scan_scalar(c, hits);
}

}    // namespace fastpair
}    // namespace pericrack
