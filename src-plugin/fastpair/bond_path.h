// The common shape of the bond paths of pair_style peri/pmb/fast (fastpair/grid_path.h: the lattice
// grid; fastpair/cache_path.h: the bond cache) and what the pair style hands them: this rank's atoms
// as LAMMPS holds them, the breaking rule of the step, and the step's flags. Unlike the pure kernels
// beside them (grid_kernel.h, grid_layout.h, bond_cache.h, cache_kernel.h) these classes are glue to
// LAMMPS' atoms; they reach the bonds through pericrack::PeriBonds / BondRows only.
#ifndef PERICRACK_FASTPAIR_BOND_PATH_H
#define PERICRACK_FASTPAIR_BOND_PATH_H

#include "host/peri_bonds.h"
#include "lmptype.h"

#include <vector>

namespace LAMMPS_NS {
class Atom;
class Domain;
class Pair;
}    // namespace LAMMPS_NS

namespace pericrack {
namespace fastpair {

// This rank's atoms (pointers into LAMMPS' Atom): valid while LAMMPS does not grow, sort or
// exchange them, i.e. for one step or one re-neighbouring.
struct AtomView {
  int nlocal = 0, nghost = 0, ntypes = 0;
  double **x = nullptr, **x0 = nullptr, **f = nullptr;
  double *vfrac = nullptr;
  double *s0 = nullptr;      // per-atom critical stretch (the older hosts' rule)
  double *smin = nullptr;    // per-atom minimum stretch of the previous step (newer hosts), else null
  const int *type = nullptr;
  const LAMMPS_NS::tagint *tag = nullptr;
  LAMMPS_NS::Atom *atom = nullptr;    // for map() only
  int nall() const { return nlocal + nghost; }
  // local or ghost index of an atom ID, -1 when this rank does not see it
  int map(LAMMPS_NS::tagint t) const;
};
AtomView atom_view(LAMMPS_NS::Atom *atom);

// The breaking rule of one step and the threshold statistic it accumulates for the next. The lean
// paths (one type) break a bond when its stretch exceeds the smaller threshold of its two ends
// (s0_now) and keep per atom the largest candidate s00 - alpha * stretch over its bonds (s0_next).
// Under the minimum-stretch rule of newer hosts the threshold of an atom is s00 - alpha * smin
// (alpha >= 0), and tracking with s00 = 0, alpha = 1 keeps -smin exactly (a negation). The generic
// path breaks by the host's rule itself and, under the minimum-stretch rule, accumulates the
// smallest stretch per atom (smin_next).
class ThresholdState {
 public:
  // Before the bonds of a step: s0_next set to -inf ("none yet"); s0_now, s00, alpha as above.
  // s0_next: per local atom (PairPeriPMB's s0_new); s00, alpha: the coefficients of type pair 1-1.
  void begin(const AtomView &a, double *s0_next, bool generic, double s00, double alpha);
  // After them: the state the next step breaks by (atom->s0, atom->smin); an atom without intact
  // bonds breaks none.
  void finish(const AtomView &a) const;

  const double *s0_now = nullptr;    // per local and ghost atom: the threshold this step breaks by
  double *s0_next = nullptr;         // per local atom: the statistic being accumulated
  double s00 = 0.0, alpha = 0.0;     // its candidate s00 - alpha * stretch
  std::vector<double> smin_next;     // generic path, minimum-stretch rule: per local atom

 private:
  bool smin_lean_ = false;           // lean path under the minimum-stretch rule
  double type_s00_ = 0.0, type_alpha_ = 0.0;
  std::vector<double> thr_;          // the storage of s0_now when smin_lean_
};

// The lattice-grid kernel of a step (fastpair/grid_kernel.h: its three precisions).
enum class GridKernel { Double = 0, Mixed = 1, Single = 2 };    // the values of peri/pmb/fast's restart

// What the pair style decided for this step, and where its energy and virial go.
struct Step {
  LAMMPS_NS::Pair *pair = nullptr;    // ev_tally, its flags, eatom / vatom and the global sums
  LAMMPS_NS::Domain *domain = nullptr;
  int eflag = 0;
  int newton_pair = 0;
  bool tally_computes = false;   // the pair has tally computes (Pair::num_tally_compute > 0)
  bool periodic = false;         // the box has periodic directions
  GridKernel kernel = GridKernel::Double;    // grid: this step's kernel
  bool generic = false;          // cache: the general loop (types, volumes, tally computes)
};

// A way of evaluating the bonds of this rank between two re-neighbourings.
class BondPath {
 public:
  virtual ~BondPath() = default;
  // at a re-neighbouring: keep the layout and update it in place; false: build it afresh
  virtual bool update(const AtomView &a) = 0;
  // lay the bonds out afresh; false: they do not fit this path (nothing kept)
  virtual bool build(const AtomView &a) = 0;
  // One step: each bond's force into a.f, bonds that break out of the bond rows, the threshold
  // statistic into thr, energy and virial into the pair (as peri/pmb tallies them).
  virtual void forces(const AtomView &a, ThresholdState &thr, const Step &step) = 0;
  virtual void release() = 0;
  virtual double memory_bytes() const = 0;
};

}    // namespace fastpair
}    // namespace pericrack

#endif
