// pair_style peri/pmb/fast: the physics of LAMMPS' peri/pmb, evaluated from a bond cache.
//
// Reuses PairPeriPMB's coefficients, init_one, restart and single(); replaces compute() and the
// neighbour request. See doc/pair_peri_pmb_fast.md for the design and its exactness argument.
#ifndef PERICRACK_PAIR_PERI_PMB_FAST_H
#define PERICRACK_PAIR_PERI_PMB_FAST_H

#include "pair_peri_pmb.h"
#include "peri_bonds.h"

#include <cstdint>
#include <vector>

namespace LAMMPS_NS {

class PairPeriPMBFast : public PairPeriPMB {
 public:
  PairPeriPMBFast(class LAMMPS *);
  ~PairPeriPMBFast() override;
  void compute(int, int) override;
  void init_style() override;
  double memory_usage() override;

  // for tests and the log: how often the cache was rebuilt, and its size
  bigint cache_builds() const { return nbuilds_; }

 private:
  void rebuild_cache();
  bool cache_pass(bool assume_symmetric);
  void rebuild_contacts();
  void contact_forces(int eflag);
  bool cache_stale() const;
  void break_reverse(int j, tagint itag);
  template <bool PERIODIC> void bond_forces(int eflag);
  template <bool EV> void bond_forces_uniform(int eflag);

  pericrack::PeriBonds bonds_;
  double lc_ = 0.0;
  bool short_list_ = false;    // neighbour list cut at the contact range (uniform vfrac only)
  bool uniform_ok_ = false;    // one type and one vfrac: the lean path
  bool prefetch_ = true;       // prefetch later atoms' bond rows (PERICRACK_PMB_FAST_NOPREFETCH=1: off)

  // bond cache, valid between two re-neighbourings: for each local atom i, the bonds it
  // evaluates (each bond between two local atoms once, at its lower index; bonds to ghosts at
  // the local end). They sit in the first slots of i's partner row; entry boff_[i] + k holds the
  // index of the other end of slot k (flag BOTH: both halves are evaluated here).
  std::vector<int> boff_;
  std::vector<int> bent_;
  // contact pairs when the neighbour list is the full-horizon one (non-uniform vfrac)
  std::vector<int> coff_, cj_;

  // state the cache was built for
  bool have_cache_ = false;
  int c_nlocal_ = -1, c_nghost_ = -1;
  int *c_npartner_ = nullptr;
  tagint **c_partner_ = nullptr;
  bool c_built_ = false;
  bigint nbuilds_ = 0, nreordered_ = 0, nasym_ = 0;
  double time_[3];    // cache, contact, bonds (seconds, this rank)

  // per-atom scratch of the bond kernel
  std::vector<int> kj_, ks_, kt_;
  std::vector<double> kdx_, kdy_, kdz_, kr0_, kst_, kfi_, kfj_, kdr_, kri_, krj_, kvj_, kK_, kD_;
  std::vector<double> ktab_k_, ktab_d_, ktab_s00_, ktab_a_;
};

}    // namespace LAMMPS_NS

#endif
