// The bonds of pair_style peri/lps/fast: peri/lps's two passes over the bond families (the
// dilatation of every atom, then the force of every bond), with what does not change between two
// re-neighbourings looked up once: the local or ghost index of each partner and the influence
// omega of each bond (from the reference positions). Each step evaluates the bonds in the order of
// the partner rows with the host's arithmetic (lps/lps.h), so that it rounds as peri/lps does.
// Glue to LAMMPS' atoms like cache_path.h; the bonds through pericrack::BondRows only.
#ifndef PERICRACK_FASTPAIR_LPS_PATH_H
#define PERICRACK_FASTPAIR_LPS_PATH_H

#include "fastpair/bond_path.h"
#include "fastpair/lps_kernel.h"

#include <vector>

namespace pericrack {
namespace fastpair {

class LpsPath {
 public:
  // the bonds and coefficients of the pair (init_style), lc the lattice spacing; uniform: one
  // atom type and one particle volume for every atom
  void configure(const PeriBonds &bonds, const LpsCoeffs &coeffs, double lc, bool uniform);
  // At a re-neighbouring: each local atom's partners looked up; a partner this rank does not see
  // is a broken bond (as peri/lps breaks it).
  void build(const AtomView &a, LAMMPS_NS::Domain *domain, bool periodic);
  // theta of every local atom (peri/lps's compute_dilatation), from the weighted volumes m
  void dilatation(const AtomView &a, const double *m, double *theta, const Step &step) const;
  // One step's bond forces into a.f (theta and m of local and ghost atoms), bonds that break out
  // of the rows, energy and virial into the pair; s0_next: the pair's per-atom s0 candidates
  // (PairPeriLPS::s0_new), then the atoms' s0 (and smin where the host keeps it) for the next step.
  void forces(const AtomView &a, const double *m, const double *theta, const Step &step, double *s0_next);
  double memory_bytes() const;

 private:
  PeriBonds bonds_;
  LpsCoeffs coeffs_;
  double half_lc_ = 0.0;
  bool uniform_ = false;
  // per local atom i its slots off[i] .. off[i + 1] - 1, one per entry of its partner row and
  // padding to a multiple of LPS_ROW_PAD (the kernels' loops then have no scalar remainder): the
  // other end's index (i itself for a padding slot or a bond broken at the build), omega and the
  // reference length (1 in a padding slot)
  std::vector<int> off_, j_;
  std::vector<double> omega_, r0_;
  std::vector<double> smin_next_;    // per local atom, hosts with the minimum-stretch rule
  // one row's scratch for the kernels (fastpair/lps_kernel.h): bond vectors and results
  mutable struct Scratch {
    std::vector<double> dx, dy, dz, out, stretch, e, lam, cand;
    std::vector<unsigned char> brk;
  } k_;
  LpsRow row(const AtomView &a, int i, const Step &step) const;
  static int padded(int n) { return (n + LPS_ROW_PAD - 1) / LPS_ROW_PAD * LPS_ROW_PAD; }
};

}    // namespace fastpair
}    // namespace pericrack

#endif
