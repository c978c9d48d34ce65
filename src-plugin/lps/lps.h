// The state-based linear peridynamic solid (LPS; Silling, Epton, Weckner, Xu and Askari 2007) in
// the conventions of LAMMPS' pair_style peri/lps (and peri/ves, peri/eps, which share its
// weighted volume and dilatation): every formula of the model that pericrack uses, once.
//
// Notation as in pmb/pmb.h: a bond joins i to j, xi = x0_j - x0_i its reference vector,
// r0 = |xi|, e = r - r0 its extension, V_j the volume of j, lambda the partial-volume factor
// (pmb::horizon_scale). K, G the bulk and shear moduli of pair_coeff, m_i the weighted volume,
// theta_i the dilatation. No LAMMPS headers: unit-tested in tests/unit/test_lps_model.cpp.
#ifndef PERICRACK_LPS_LPS_H
#define PERICRACK_LPS_LPS_H

#include "pmb/pmb.h"

#include <cmath>

namespace pericrack {
namespace lps {

// ---- the state ----------------------------------------------------------------------------------

// The host's influence function omega(xi) = 1 / |xi|.
inline double influence(double r0) { return 1.0 / r0; }

// One bond's share of the weighted volume m_i = sum_j omega |xi|^2 V_j lambda, from the squared
// reference length (taken from x0, as the host does) and the bond's stored length r0 (for lambda).
inline double weighted_volume_term(double rsq0, double r0, double vfrac_j, double delta, double half_lc)
{
  return influence(std::sqrt(rsq0)) * rsq0 * vfrac_j * pmb::horizon_scale(r0, delta, half_lc);
}

// One bond's share of the dilatation's sum, omega r0 e V_j lambda; theta_i = 3 / m_i times the sum
// over the intact bonds (zero for a point whose weighted volume is zero).
inline double dilatation_term(double omega, double r0, double e, double vfrac_j, double lambda)
{
  return omega * r0 * e * vfrac_j * lambda;
}
inline double dilatation(double sum, double m) { return m != 0.0 ? (3.0 / m) * sum : 0.0; }

// The deviatoric extension e^d = e - theta r0 / 3.
inline double deviatoric_extension(double e, double theta, double r0) { return e - theta * r0 / 3.0; }

// ---- energy -------------------------------------------------------------------------------------

// The strain energy density W_i = K theta_i^2 / 2 + (15 G / (2 m_i)) sum_j omega (e^d)^2 V_j lambda,
// whose derivative is peri/lps's force. Its two parts: the volumetric one, and one bond's share of
// the deviatoric one.
inline double volumetric_energy(double bulk, double theta) { return 0.5 * bulk * (theta * theta); }
inline double deviatoric_energy_term(double shear, double m, double omega, double ed, double vfrac_j,
                                     double lambda)
{
  return m > 0.0 ? 7.5 * (shear / m) * omega * (ed * ed) * vfrac_j * lambda : 0.0;
}
// What peri/lps tallies per atom (compute pe/atom) for one bond: half of its share of W's deviatoric
// part (the pair halves it as if the bond's energy were shared by its two ends, which a state-based
// energy density is not); the volumetric part it tallies in full.
inline double host_tally_deviatoric_term(double shear, double m, double omega, double ed, double vfrac_j,
                                         double lambda)
{
  return 0.5 * deviatoric_energy_term(shear, m, omega, ed, vfrac_j, lambda);
}

// ---- force --------------------------------------------------------------------------------------
//
// peri/lps's force density on i along a bond (the force on i is -(t / r) (x_i - x_j)), in its
// arithmetic operation for operation (the products grouped as it groups them, so that
// pair_style peri/lps/fast rounds as it does):
//   t = ((3K - 5G) V_j lambda) (omega theta_i / m_i + omega theta_j / m_j) r0
//     + (15 G V_j lambda) (omega / m_i + omega / m_j) e,
// zero unless both weighted volumes are positive. The two bracketed coefficients do not change
// between steps.
inline double dilatational_coefficient(double bulk, double shear, double vfrac_j, double lambda)
{
  return (((3.0 * bulk) - (5.0 * shear)) * vfrac_j) * lambda;
}
inline double deviatoric_coefficient(double shear, double vfrac_j, double lambda) { return 15.0 * ((shear * vfrac_j) * lambda); }
// (Without a branch in the arithmetic, so that the vectorised kernels evaluate it the same way:
// the divisions take 1 for a weighted volume that is not positive, whose result is not used.)
inline double force_density(double p_dil, double p_dev, double omega, double r0, double e, double theta_i, double m_i,
                            double theta_j, double m_j)
{
  const bool both = (m_i > 0.0) & (m_j > 0.0);
  const double mi = m_i > 0.0 ? m_i : 1.0, mj = m_j > 0.0 ? m_j : 1.0;
  const double t = p_dil * ((omega * theta_i / mi) + (omega * theta_j / mj)) * r0 + p_dev * ((omega / mi) + (omega / mj)) * e;
  return both ? t : 0.0;
}
// peri/lps's short-range contact stiffness (pmb::contact_force_density): 15 times the PMB bond of
// the same bulk modulus, 18 K / (pi delta^4), from the squared horizon
inline double contact_stiffness(double bulk, double delta_sq) { return (15.0 * 18.0 * bulk) / (M_PI * delta_sq * delta_sq); }

// ---- stability ----------------------------------------------------------------------------------
//
// peri/lps's force density on i along each bond is
//   t = [(3K - 5G) omega r0 (theta_i / m_i + theta_j / m_j) + 15 G omega (1/m_i + 1/m_j) e] V_j lambda.
// Linearised, its stiffness has two parts. The e-term is a bond-based spring of micromodulus
// function C_ij = 15 G omega (1/m_i + 1/m_j) (the PMB bond's c / |xi|). The theta-term couples i to
// its partners' partners; a row sum of its absolute entries (Gershgorin) is
//   2 |K - 5G/3| (g_i^2 + sum_j 3 omega r0 V_j lambda g_j / m_j),  g_i = (3 / m_i) sum_j omega r0 V_j lambda
// (g_i bounds the dilatation of a unit displacement of one point, summed over the family). The
// step of velocity Verlet is stable below 2 / sqrt(lambda_max(stiffness) / rho), and with the row
// sums that gives Silling and Askari's form dt < sqrt(2 rho / S_i) with
//   S_i = sum_j C_ij V_j lambda + |K - 5G/3| (g_i^2 + sum_j 3 omega r0 V_j lambda g_j / m_j).
// At Poisson's ratio 1/4 (3K = 5G) the second part vanishes and, in the continuum of an interior
// point, the first one equals PMB's: C = 30 G / (pi delta^4) / |xi| = 18 K / (pi delta^4) / |xi|.

// the spring part of one bond: C_ij V_j lambda
inline double spring_stiffness(double shear, double m_i, double m_j, double omega, double vfrac_j, double lambda)
{
  const double inv = (m_i > 0.0 ? 1.0 / m_i : 0.0) + (m_j > 0.0 ? 1.0 / m_j : 0.0);
  return 15.0 * shear * omega * inv * vfrac_j * lambda;
}
// g_i is the dilatation of a unit extension of every bond: dilatation() of the sum of
// dilatation_term(omega, r0, 1, V_j, lambda) over the intact bonds. One partner's share of the
// coupling through its own family, 3 omega r0 V_j lambda g_j / m_j:
inline double partner_coupling(double omega, double r0, double vfrac_j, double lambda, double g_j, double m_j)
{
  return dilatation(dilatation_term(omega, r0, 1.0, vfrac_j, lambda) * g_j, m_j);
}
// the coefficient of the dilatational part, |K - 5G/3|
inline double dilatation_modulus(double bulk, double shear) { return std::fabs(bulk - 5.0 * shear / 3.0); }

// ---- the continuum -------------------------------------------------------------------------------

inline double bulk_modulus(double young, double poisson) { return young / (3.0 * (1.0 - 2.0 * poisson)); }
inline double shear_modulus(double young, double poisson) { return young / (2.0 * (1.0 + poisson)); }

// Weighted volume of an interior point in the continuum, m = int_H omega |xi|^2 dV = pi delta^4.
inline double continuum_weighted_volume(double delta) { return M_PI * delta * delta * delta * delta; }

// ---- fracture ------------------------------------------------------------------------------------
//
// The critical stretch for a given G0, after Silling and Askari's (2005) derivation for PMB: G0 is
// the energy, per unit area of a plane, of the state in which every bond across the plane has
// the stretch s0 and no other bond is stretched. Written as W = (K - 5G/3) theta^2 / 2 +
// (15 G / (2 m)) sum omega e^2 V (the same W when m is the family's own weighted volume), the state's
// energy has two parts (continuum, m = pi delta^4, omega = 1/|xi|):
//  - the pairwise part: (15 G / m) omega (s0 |xi|)^2 V V per crossing bond, Silling and Askari's
//    integral with c = 30 G / m: pi (30 G / m) s0^2 delta^5 / 10 = 3 G s0^2 delta;
//  - the dilatation of the points at distance z = t delta from the plane, whose bonds beyond it
//    (a cap of the family) are stretched: theta = 6 s0 (1/4 - t/3 + t^4/12), giving
//    2 int_0^delta (K - 5G/3) theta^2 / 2 dz = (26/45) (K - 5G/3) s0^2 delta.
// So G0 = (3 G + (26/45) (K - 5G/3)) delta s0^2; at nu = 1/4 (3K = 5G) it is PMB's 9 K delta s0^2 / 5.
// The relation is that of this state; docs/lps.md gives the split bar that checks it.
inline double g0_coefficient(double bulk, double shear) { return 3.0 * shear + (26.0 / 45.0) * (bulk - 5.0 * shear / 3.0); }
inline double g0(double s0, double bulk, double shear, double delta) { return g0_coefficient(bulk, shear) * delta * s0 * s0; }
inline double critical_stretch(double g0, double bulk, double shear, double delta)
{
  return std::sqrt(g0 / (g0_coefficient(bulk, shear) * delta));
}

}    // namespace lps
}    // namespace pericrack

#endif
