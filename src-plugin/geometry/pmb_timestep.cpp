#include "geometry/pmb_timestep.h"

#include <cmath>
#include <limits>

namespace pericrack {

double pmb_bond_stiffness(double c, double vfrac_j, double r0, double delta, double lc)
{
  return c * vfrac_j * pmb_horizon_scale(r0, delta, 0.5 * lc) / r0;
}

double critical_timestep(double density, double stiffness_sum)
{
  if (!(stiffness_sum > 0.0)) return std::numeric_limits<double>::infinity();
  return std::sqrt(2.0 * density / stiffness_sum);
}

}    // namespace pericrack
