#include "pmb/pmb.h"

namespace pericrack {
namespace pmb {

// The root in (0, 1) of the Rayleigh equation for xi = c_R / c_s, with c_s = sqrt(mu / rho),
// c_p = sqrt((lambda + 2 mu) / rho).
double rayleigh_speed(double young, double poisson, double density)
{
  const double mu = young / (2.0 * (1.0 + poisson));
  const double lambda = young * poisson / ((1.0 + poisson) * (1.0 - 2.0 * poisson));
  const double cs = std::sqrt(mu / density);
  const double k2 = mu / (lambda + 2.0 * mu);    // (c_s / c_p)^2
  // R(xi) = (2 - xi^2)^2 - 4 sqrt(1 - xi^2) sqrt(1 - k2 xi^2): R(0+) = 0 with R > 0 just above
  // (for nu in (-1, 0.5)), R(1) = 1 > 0 and one root in between with R < 0 left of it; bisect on
  // R(xi) / xi^2, which is negative near 0 and positive at 1
  auto f = [&](double xi) {
    const double x2 = xi * xi;
    return ((2.0 - x2) * (2.0 - x2) - 4.0 * std::sqrt(1.0 - x2) * std::sqrt(1.0 - k2 * x2)) / x2;
  };
  double lo = 1e-3, hi = 1.0;
  if (!(f(lo) < 0.0)) return 0.0;
  for (int it = 0; it < 200; it++) {
    const double mid = 0.5 * (lo + hi);
    (f(mid) < 0.0 ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi) * cs;
}

}    // namespace pmb
}    // namespace pericrack
