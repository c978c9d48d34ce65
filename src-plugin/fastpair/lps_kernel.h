// The per-bond arithmetic of pair_style peri/lps/fast: one atom's bonds (the slots of its partner
// row), element by element in peri/lps's arithmetic (lps/lps.h), so that it vectorises and rounds
// exactly like the stock pair (built without FMA contraction). The sums over a row stay with the
// caller, in the row's order. No LAMMPS headers: unit-tested in tests/unit/test_lps_kernel.cpp.
#ifndef PERICRACK_FASTPAIR_LPS_KERNEL_H
#define PERICRACK_FASTPAIR_LPS_KERNEL_H

namespace pericrack {
namespace fastpair {

// The n slots of atom i. Per slot: the other end j (an index into the per-atom arrays; every
// slot names a valid atom, a broken one its own atom), the bond vector x_i - x_j (dx, dy, dz), the
// reference length r0 and the influence omega. Per atom: vfrac, the horizon of i's type with the
// other end's type (delta_of_type) and its type, or with uniform the one volume vfrac1 and
// horizon delta1 of a body of one type; theta and m (the dilatation and weighted volume).
struct LpsRow {
  int n = 0;    // a multiple of LPS_ROW_PAD
  const int *j = nullptr;
  const double *dx = nullptr, *dy = nullptr, *dz = nullptr, *r0 = nullptr, *omega = nullptr;
  const double *vfrac = nullptr, *delta_of_type = nullptr, *theta = nullptr, *m = nullptr;
  const int *type = nullptr;
  bool uniform = false;
  double vfrac1 = 0.0, delta1 = 0.0;
  double half_lc = 0.0;
  double theta_i = 0.0, m_i = 0.0, bulk = 0.0, shear = 0.0;    // of atom i (forces)
  // the breaking rule (forces): smin_rule, stretch > s00 - alpha max(state_i, state_j) with state
  // the smallest stretch of the previous step (pmb::breaks_smin); else stretch > min(state_i,
  // state_j) with state the critical stretch s0 (pmb::breaks_min_s0). s00, alpha per type of the
  // other end (s00_of_type, alpha_of_type) or, uniform, s00_1 and alpha_1.
  bool smin_rule = false;
  const double *state = nullptr, *s00_of_type = nullptr, *alpha_of_type = nullptr;
  double state_i = 0.0, s00_1 = 0.0, alpha_1 = 0.0;
};

// The kernels take rows of a multiple of this many slots (padding slots: the atom itself, r0 1).
constexpr int LPS_ROW_PAD = 8;

// x_i - x_j of each slot from the contiguous positions xf (no periodic images)
void lps_bond_vectors(int n, const int *j, const double *xf, const double *xi, double *dx, double *dy, double *dz);

// Each slot's share of the dilatation's sum, omega r0 e V_j lambda.
void lps_dilatation_terms(const LpsRow &b, double *term);

// Each slot's force factor fb (the force on i is fb (x_i - x_j)), stretch, extension e,
// partial-volume factor lambda, whether the bond breaks (1) or not (0), and the candidate
// s00 - alpha stretch of the threshold statistic (pmb::threshold_candidate).
void lps_force_terms(const LpsRow &b, double *fb, double *stretch, double *e, double *lambda, unsigned char *breaks,
                     double *candidate);

}    // namespace fastpair
}    // namespace pericrack

#endif
