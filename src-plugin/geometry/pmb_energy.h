// Energy of bond-based PMB peridynamics, in the conventions of LAMMPS' pair_style peri/pmb.
//
// The micropotential of a bond xi = x0_j - x0_i with stretch s is w = c s^2 |xi| / 2 per unit
// volume squared, so one bond holds the energy 1/2 c s^2 |xi| lambda V_i V_j, lambda being
// peri/pmb's partial-volume factor (pmb_horizon_scale). Half of it belongs to each end: the
// strain energy density (per unit volume of point i) of the half-bond i->j is 1/4 c s^2 |xi|
// lambda V_j, which is exactly what peri/pmb tallies per atom (0.5 * rk * dr, split over the two
// halves; rk = c V_j lambda s is the bond force density, dr = |xi| s the extension).
#ifndef PERICRACK_PMB_ENERGY_H
#define PERICRACK_PMB_ENERGY_H

#include "geometry/pmb_timestep.h"

#include <cmath>

namespace pericrack {

// Strain energy density at end i of the half-bond i->j (energy per unit volume of i), from the
// current length r and the reference length r0, with peri/pmb's order of operations (its round-
// off guard on |r - r0| included).
inline double pmb_half_bond_energy_density(double c, double vfrac_j, double r, double r0,
                                           double delta, double half_lc)
{
  double dr = r - r0;
  if (std::fabs(dr) < 2.2204e-016) dr = 0.0;
  const double stretch = dr / r0;
  const double rk = (c * vfrac_j) * pmb_horizon_scale(r0, delta, half_lc) * stretch;
  return 0.25 * rk * dr;
}

// Critical energy release rate of 3-D bond-based PMB in the continuum (Silling and Askari 2005):
// the energy of all bonds that cross a unit area of a plane, each at the critical stretch s0,
// G0 = pi c s0^2 delta^5 / 10. With PMB's micromodulus c = 18 K / (pi delta^4) this is
// 9 K delta s0^2 / 5: the two usual formulas are the same number.
inline double pmb_g0(double c, double s0, double delta)
{
  return M_PI * c * s0 * s0 * std::pow(delta, 5) / 10.0;
}

inline double pmb_g0_from_bulk(double bulk_modulus, double s0, double delta)
{
  return 9.0 * bulk_modulus * delta * s0 * s0 / 5.0;
}

}    // namespace pericrack

#endif
