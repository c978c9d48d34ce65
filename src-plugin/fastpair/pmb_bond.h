// The PMB bond of LAMMPS' pair_style peri/pmb, once: every path of peri/pmb/fast (bond cache,
// lattice grid, scalar tallies) derives its bond arithmetic from these functions, in peri/pmb's
// order of operations, so that a double path rounds exactly like the stock pair. No LAMMPS
// headers: unit-tested in tests/unit/test_fastpair.cpp.
#ifndef PERICRACK_FASTPAIR_PMB_BOND_H
#define PERICRACK_FASTPAIR_PMB_BOND_H

#include <cmath>

namespace pericrack {
namespace fastpair {

// peri/pmb sets an extension |r - r0| below this to zero
constexpr double DR_ROUNDOFF = 2.2204e-016;

// extension of a bond of current length r and reference length r0, with peri/pmb's round-off guard
inline double pmb_extension(double r, double r0)
{
  const double dr = r - r0;
  return std::fabs(dr) < DR_ROUNDOFF ? 0.0 : dr;
}

// the bond force density rk = (c V_j lambda) s, from the stiffness factor ks = c V_j lambda
inline double pmb_rk(double ks, double stretch) { return ks * stretch; }

// the factor that multiplies the bond vector x_i - x_j into the force on i: -(rk / r), zero at
// r = 0 (peri/pmb applies no force to coincident points)
inline double pmb_force_factor(double rk, double r)
{
  const double rs = r > 0.0 ? r : 1.0;
  return r > 0.0 ? -(rk / rs) : 0.0;
}

// one bond, from the squared current length: stretch, extension, rk and the force factor
struct PmbBond {
  double r, dr, stretch, rk, fbond;
};
inline PmbBond pmb_bond(double rsq, double r0, double ks)
{
  PmbBond b;
  b.r = std::sqrt(rsq);
  b.dr = pmb_extension(b.r, r0);
  b.stretch = b.dr / r0;
  b.rk = pmb_rk(ks, b.stretch);
  b.fbond = pmb_force_factor(b.rk, b.r);
  return b;
}

// peri/pmb's short-range contact: two particles at reference distance r0 = sqrt(rsq0) repel when
// closer than d = min(0.9 r0, 1.35 lc) (lc the lattice spacing); CONTACT_LC is the range's bound in
// lattice spacings.
constexpr double CONTACT_LC = 1.35;
inline double contact_distance(double rsq0, double lc) { return std::fmin(0.9 * std::sqrt(rsq0), CONTACT_LC * lc); }

// Every pair in contact has r^2 below this bound (with room for the rounding of r and d), so a
// pair at or above it can be passed over without a square root; the bound depends on the
// reference positions only (d^2 without the square root of contact_distance). It is a float,
// rounded up (a candidate pair's list entry then takes 8 bytes, not 12): at most 1.2e-7 above
// d^2, so a pair that the bound lets through is then decided by r < d.
inline float contact_reach_rsq(double rsq0, double lc)
{
  const double dmax = CONTACT_LC * lc;
  const double b = std::fmin(0.81 * rsq0, dmax * dmax) * (1.0 + 1e-10);
  const float f = static_cast<float>(b);
  return static_cast<double>(f) >= b ? f : std::nextafter(f, INFINITY);
}

// the energy peri/pmb tallies for one half of a bond (its 0.5 * rk * dr, halved per half)
inline double pmb_half_energy(double rk, double dr) { return 0.5 * ((0.5 * rk) * dr); }

}    // namespace fastpair
}    // namespace pericrack

#endif
