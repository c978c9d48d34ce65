// Stable explicit time step of bond-based PMB peridynamics (Silling and Askari 2005).
//
// For velocity Verlet the step is stable when dt < sqrt(2 rho_i / sum_j C_ij V_j / |xi_ij|) at
// every point i, summed over its intact bonds. The bond stiffness is the one LAMMPS' peri/pmb
// applies, with its partial-volume factor near the horizon.
#ifndef PERICRACK_PMB_TIMESTEP_H
#define PERICRACK_PMB_TIMESTEP_H

#include <cmath>

namespace pericrack {

// peri/pmb's partial-volume factor: 1 inside, falling linearly to 0 over the last lattice
// spacing (2 half_lc) centred on the horizon delta. Written in peri/pmb's order of operations and
// without a branch: pair_style peri/pmb/fast evaluates it in its vectorised kernels and must round
// exactly like the stock pair.
inline double pmb_horizon_scale(double r0, double delta, double half_lc)
{
  const double s = (-1.0 / (2 * half_lc)) * (r0) + (1.0 + ((delta - half_lc) / (2 * half_lc)));
  return std::fabs(r0 - delta) <= half_lc ? s : 1.0;
}

// stiffness of one bond seen from its end i: force density per unit displacement of the other end
double pmb_bond_stiffness(double c, double vfrac_j, double r0, double delta, double lc);

// sqrt(2 rho / stiffness); infinite for a point without bonds
double critical_timestep(double density, double stiffness_sum);

}    // namespace pericrack

#endif
