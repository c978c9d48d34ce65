// The per-bond arithmetic of pair_style peri/lps/fast: one atom's bonds (the slots of its partner
// row), element by element in peri/lps's arithmetic (lps/lps.h), so that it vectorises and rounds
// exactly like the stock pair (built without FMA contraction). The sums over a row stay with the
// caller, in the row's order. No LAMMPS headers: unit-tested in tests/unit/test_lps_kernel.cpp.
#ifndef PERICRACK_FASTPAIR_LPS_KERNEL_H
#define PERICRACK_FASTPAIR_LPS_KERNEL_H

namespace pericrack {
namespace fastpair {

// The n slots of atom i. Per slot: the other end j (an index into the per-atom arrays; every
// slot names a valid atom, a broken one its own atom), the reference length r0 and the influence
// omega. The bond vectors x_i - x_j: gathered from the contiguous positions xf (with xi) when xf
// is set, else given (dx, dy, dz: periodic images taken by the caller). Per atom: vfrac, the
// horizon of i's type with the other end's type (delta_of_type) and its type, or with uniform
// the one volume vfrac1 and horizon delta1 of a body of one type; theta and m (the dilatation
// and weighted volume).
struct LpsRow {
  int n = 0;
  const int *j = nullptr;
  const double *xf = nullptr, *xi = nullptr;
  const double *dx = nullptr, *dy = nullptr, *dz = nullptr, *r0 = nullptr, *omega = nullptr;
  const double *vfrac = nullptr, *delta_of_type = nullptr, *theta = nullptr, *m = nullptr;
  const int *type = nullptr;
  bool uniform = false;
  double vfrac1 = 0.0, delta1 = 0.0;
  double half_lc = 0.0;
  double theta_i = 0.0, m_i = 0.0, bulk = 0.0, shear = 0.0;    // of atom i (forces)
};

// Each slot's share of the dilatation's sum, omega r0 e V_j lambda.
void lps_dilatation_terms(const LpsRow &b, double *term);

// Each slot's force factor fb (the force on i is fb (x_i - x_j)), stretch, extension e and
// partial-volume factor lambda; with xf, also the bond vector (dxo, dyo, dzo).
void lps_force_terms(const LpsRow &b, double *fb, double *stretch, double *e, double *lambda, double *dxo,
                     double *dyo, double *dzo);

}    // namespace fastpair
}    // namespace pericrack

#endif
