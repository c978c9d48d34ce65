// The bond-based PMB model (prototype microelastic brittle; Silling and Askari 2005) in the
// conventions of LAMMPS' pair_style peri/pmb: every formula of the model, once.
//
// Every path of the plugin calls these functions: the fast pair's bond cache and its scalar
// tallies, fix peri/energy, fix peri/timestep, compute crack/tip. The two hand-vectorised
// lattice-grid kernels (fastpair/grid_kernel.cpp) are translations of them into AVX-512
// intrinsics for speed; tests/unit/test_fastpair.cpp compares each kernel with these functions
// bond by bond. The expressions keep peri/pmb's order of operations, so that a double path rounds
// exactly like the stock pair. No LAMMPS headers: unit-tested in tests/unit/test_pmb_model.cpp.
//
// Notation: a bond joins point i to point j; r0 = |xi| its reference length, r its current one,
// s = (r - r0) / r0 its stretch; c the micromodulus, delta the horizon, lc the lattice spacing
// (PERI's particle spacing), V_j the volume of j.
#ifndef PERICRACK_PMB_PMB_H
#define PERICRACK_PMB_PMB_H

#include <cmath>

namespace pericrack {
namespace pmb {

// ---- kinematics ---------------------------------------------------------------------------------

// peri/pmb sets an extension |r - r0| below this to zero (its round-off guard)
constexpr double DR_ROUNDOFF = 2.2204e-016;

// extension r - r0 of a bond, with the round-off guard
inline double extension(double r, double r0)
{
  const double dr = r - r0;
  return std::fabs(dr) < DR_ROUNDOFF ? 0.0 : dr;
}

// stretch s = (r - r0) / r0 from the extension
inline double stretch(double dr, double r0) { return dr / r0; }

// peri/pmb's partial-volume factor lambda: 1 inside, falling linearly to 0 over the last lattice
// spacing (2 half_lc) centred on the horizon delta. Without a branch in the arithmetic: the
// vectorised kernels evaluate it the same way.
inline double horizon_scale(double r0, double delta, double half_lc)
{
  const double s = (-1.0 / (2 * half_lc)) * (r0) + (1.0 + ((delta - half_lc) / (2 * half_lc)));
  return std::fabs(r0 - delta) <= half_lc ? s : 1.0;
}

// ---- force --------------------------------------------------------------------------------------

// the bond force density on i, rk = ks s, from the stiffness factor ks = c V_j lambda
inline double force_density(double ks, double stretch) { return ks * stretch; }

// the factor that multiplies the bond vector x_i - x_j into the force density on i: -(rk / r),
// zero at r = 0 (peri/pmb applies no force to coincident points)
inline double force_factor(double rk, double r)
{
  const double rs = r > 0.0 ? r : 1.0;
  return r > 0.0 ? -(rk / rs) : 0.0;
}

// one bond seen from end i, from its squared current length: length, extension, stretch, force
// density and force factor
struct Bond {
  double r, dr, stretch, rk, fbond;
};
inline Bond bond(double rsq, double r0, double ks)
{
  Bond b;
  b.r = std::sqrt(rsq);
  b.dr = extension(b.r, r0);
  b.stretch = stretch(b.dr, r0);
  b.rk = force_density(ks, b.stretch);
  b.fbond = force_factor(b.rk, b.r);
  return b;
}

// the same bond, from the material: ks = c V_j lambda(r0)
inline Bond bond(double rsq, double r0, double c, double vfrac_j, double delta, double half_lc)
{
  return bond(rsq, r0, (c * vfrac_j) * horizon_scale(r0, delta, half_lc));
}

// ---- energy -------------------------------------------------------------------------------------

// The micropotential of a bond is w = c s^2 r0 / 2 per unit volume squared, so one bond holds
// 1/2 c s^2 r0 lambda V_i V_j. Half of it belongs to each end: the strain energy density at i of
// the half-bond i->j is 1/4 c s^2 r0 lambda V_j = 1/4 rk dr, which is what peri/pmb tallies per
// atom (its 0.5 rk dr per bond seen from one end, split over the two halves of the tally).
inline double bond_energy(double rk, double dr) { return 0.5 * rk * dr; }
inline double half_bond_energy(double rk, double dr) { return 0.5 * bond_energy(rk, dr); }

// Critical energy release rate of 3-D PMB in the continuum: the energy of all bonds that cross a
// unit area, each at the critical stretch s0, G0 = pi c s0^2 delta^5 / 10
inline double g0(double c, double s0, double delta) { return M_PI * c * s0 * s0 * std::pow(delta, 5) / 10.0; }

// ---- breaking -----------------------------------------------------------------------------------

// The candidate that the threshold statistic of peri/pmb keeps per atom, s00 - alpha s: the
// largest over the atom's intact bonds becomes its next critical stretch s0 (older hosts); for
// alpha >= 0 it is s00 - alpha (the smallest stretch), the newer hosts' smin rule.
inline double threshold_candidate(double s00, double alpha, double stretch) { return s00 - (alpha * stretch); }

// Breaking rule of hosts before 2025 (29Sep2021, 4Feb2025): stretch > min(s0_i, s0_j)
inline bool breaks_min_s0(double stretch, double s0_i, double s0_j)
{
  return stretch > (s0_i < s0_j ? s0_i : s0_j);
}

// Breaking rule of newer hosts (4Jul2026): stretch > s00 - alpha max(smin_i, smin_j), smin the
// smallest stretch of each atom's intact bonds at the previous step
inline bool breaks_smin(double stretch, double s00, double alpha, double smin_i, double smin_j)
{
  return stretch > s00 - alpha * (smin_i > smin_j ? smin_i : smin_j);
}

// ---- short-range contact ------------------------------------------------------------------------

// Two particles at reference distance r0 = sqrt(rsq0) repel when closer than
// d = min(0.9 r0, 1.35 lc); CONTACT_LC is the range's bound in lattice spacings.
constexpr double CONTACT_LC = 1.35;
inline double contact_distance(double rsq0, double lc) { return std::fmin(0.9 * std::sqrt(rsq0), CONTACT_LC * lc); }

// Every pair in contact has r^2 below this bound (with room for the rounding of r and d), so a pair
// at or above it can be passed over without a square root; it depends on the reference positions
// only. A float, rounded up: at most 1.2e-7 above d^2, so a pair that it lets through is then
// decided by r < d.
inline float contact_reach_rsq(double rsq0, double lc)
{
  const double dmax = CONTACT_LC * lc;
  const double b = std::fmin(0.81 * rsq0, dmax * dmax) * (1.0 + 1e-10);
  const float f = static_cast<float>(b);
  return static_cast<double>(f) >= b ? f : std::nextafter(f, INFINITY);
}

// the contact force density on i of a pair closer than its contact distance d by dr = r - d < 0,
// from the contact stiffness kshort of the pair style (its energy: bond_energy(rk, dr))
inline double contact_force_density(double kshort, double vfrac_j, double dr, double delta)
{
  return (kshort * vfrac_j) * (dr / delta);
}
// peri/pmb's contact stiffness: a bond 15 times stiffer than the PMB bond, over the horizon
inline double contact_stiffness(double c) { return 15.0 * c; }

// ---- stability ----------------------------------------------------------------------------------

// stiffness of one bond seen from its end i: force density per unit displacement of the other end
inline double bond_stiffness(double c, double vfrac_j, double r0, double delta, double lc)
{
  return c * vfrac_j * horizon_scale(r0, delta, 0.5 * lc) / r0;
}

// Stable step of velocity Verlet at a point (Silling and Askari 2005): sqrt(2 rho / sum_j C_ij V_j
// / |xi_ij|) over its intact bonds; infinite for a point without bonds
inline double critical_timestep(double density, double stiffness_sum)
{
  if (!(stiffness_sum > 0.0)) return INFINITY;
  return std::sqrt(2.0 * density / stiffness_sum);
}

// ---- the continuum the bonds stand for (Poisson's ratio 1/4) -----------------------------------

constexpr double POISSON = 0.25;
// c = 18 K / (pi delta^4) = 12 E / (pi delta^4)
inline double bulk_modulus(double c, double delta) { return M_PI * c * delta * delta * delta * delta / 18.0; }
inline double young_modulus(double c, double delta) { return M_PI * c * delta * delta * delta * delta / 12.0; }
inline double micromodulus(double young, double delta) { return 12.0 * young / (M_PI * std::pow(delta, 4)); }

// wave speeds of an isotropic elastic solid: bar sqrt(E / rho), shear sqrt(mu / rho), and the
// Rayleigh speed (the root of the Rayleigh equation below the shear speed)
inline double bar_speed(double young, double density) { return std::sqrt(young / density); }
inline double shear_speed(double young, double poisson, double density)
{
  return std::sqrt(young / (2.0 * (1.0 + poisson)) / density);
}
double rayleigh_speed(double young, double poisson, double density);

}    // namespace pmb
}    // namespace pericrack

#endif
