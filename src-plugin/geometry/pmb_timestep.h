// Stable explicit time step of bond-based PMB peridynamics (Silling and Askari 2005).
//
// For velocity Verlet the step is stable when dt < sqrt(2 rho_i / sum_j C_ij V_j / |xi_ij|) at
// every point i, summed over its intact bonds. The bond stiffness is the one LAMMPS' peri/pmb
// applies, with its partial-volume factor near the horizon.
#ifndef PERICRACK_PMB_TIMESTEP_H
#define PERICRACK_PMB_TIMESTEP_H

namespace pericrack {

// peri/pmb's partial-volume factor: 1 inside, falling linearly to 0 over the last lattice
// spacing lc centred on the horizon delta
double pmb_horizon_scale(double r0, double delta, double lc);

// stiffness of one bond seen from its end i: force density per unit displacement of the other end
double pmb_bond_stiffness(double c, double vfrac_j, double r0, double delta, double lc);

// sqrt(2 rho / stiffness); infinite for a point without bonds
double critical_timestep(double density, double stiffness_sum);

}    // namespace pericrack

#endif
