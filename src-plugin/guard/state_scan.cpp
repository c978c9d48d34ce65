#include "guard/state_scan.h"

#include <cstdint>
#include <cstring>

namespace pericrack {

namespace {

// The top bit of the result is set exactly when d is an infinity or a NaN: its exponent field is
// all ones, and adding one unit of the exponent carries out of it into the sign position.
inline std::uint64_t nonfinite_bit(double d)
{
  std::uint64_t u;
  std::memcpy(&u, &d, sizeof u);
  constexpr std::uint64_t EXPONENT = 0x7ff0000000000000ull, EXPONENT_ONE = 0x0010000000000000ull;
  return (u & EXPONENT) + EXPONENT_ONE;
}

}    // namespace

StateScan scan_state(const double *x, const double *v, const double *f, const int *mask, int groupbit,
                     int n)
{
  std::uint64_t bits = 0;
  double v2max = 0.0;
#pragma omp simd reduction(| : bits) reduction(max : v2max)
  for (int i = 0; i < n; i++) {
    const double *xi = x + 3 * i, *vi = v + 3 * i, *fi = f + 3 * i;
    bits |= nonfinite_bit(xi[0]) | nonfinite_bit(xi[1]) | nonfinite_bit(xi[2]) | nonfinite_bit(vi[0]) |
        nonfinite_bit(vi[1]) | nonfinite_bit(vi[2]) | nonfinite_bit(fi[0]) | nonfinite_bit(fi[1]) |
        nonfinite_bit(fi[2]);
    // the group's speeds, +0 for the others: a select on the bits, without a branch
    const double v2 = vi[0] * vi[0] + vi[1] * vi[1] + vi[2] * vi[2];
    std::uint64_t u;
    std::memcpy(&u, &v2, sizeof u);
    u &= -static_cast<std::uint64_t>((mask[i] & groupbit) != 0);
    double counted;
    std::memcpy(&counted, &u, sizeof u);
    v2max = v2max < counted ? counted : v2max;
  }
  StateScan s;
  s.finite = (bits >> 63) == 0;
  s.v2max = v2max;
  return s;
}

}    // namespace pericrack
