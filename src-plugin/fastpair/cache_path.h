// The bond-cache path of pair_style peri/pmb/fast (where the lattice grid does not apply): the
// bonds each local atom evaluates, laid out from the partner rows at each re-neighbouring
// (fastpair/bond_cache.h), gathered per atom into contiguous arrays each step and evaluated by the
// cache kernels (fastpair/cache_kernel.h). Two loops: the lean one (one type, one volume, no
// periodic images) and the general one.
#ifndef PERICRACK_FASTPAIR_CACHE_PATH_H
#define PERICRACK_FASTPAIR_CACHE_PATH_H

#include "fastpair/bond_cache.h"
#include "fastpair/bond_path.h"

#include <vector>

namespace pericrack {
namespace fastpair {

class CachePath : public BondPath {
 public:
  // the bonds and coefficients of the pair (init_style); prefetch: prefetch later atoms' bond rows
  void configure(const PeriBonds &bonds, const PmbCoeffs &coeffs, double lc, bool prefetch);
  bool update(const AtomView &) override { return false; }    // always built afresh
  bool build(const AtomView &a) override;
  void forces(const AtomView &a, ThresholdState &thr, const Step &step) override;
  // the cache is not needed (the lattice grid took the bonds): an empty one for nlocal atoms
  void release_for(int nlocal);
  void release() override { release_for(0); }
  // the per-atom scratch for rows of up to max_row entries
  void reserve_scratch(int max_row);
  double memory_bytes() const override;

  long reordered() const { return cache_.reordered; }    // rows reordered by the last build
  long asymmetric_builds() const { return nasym_; }

 private:
  bool pass(const AtomView &a, bool assume_symmetric);
  template <bool PERIODIC> void general(const AtomView &a, ThresholdState &thr, const Step &step);
  template <bool EV> void uniform(const AtomView &a, ThresholdState &thr, const Step &step);

  PeriBonds bonds_;
  PmbCoeffs coeffs_;
  double lc_ = 0.0;
  bool prefetch_ = true;
  BondCache cache_;
  long nasym_ = 0;    // builds that found a local-local bond intact on one side only

  // per type pair, flat (index itype * (ntypes + 1) + jtype): micromodulus, horizon, s00, alpha
  struct TypeTable {
    int nt1 = 0;
    std::vector<double> c, delta, s00, alpha;
  } types_;
  // per-atom scratch: one atom's intact cached bonds, gathered
  struct Scratch {
    std::vector<int> entry, slot, type_pair;          // cache entry, row slot, type-pair index
    std::vector<double> dx, dy, dz, r0, vfrac_j, c, delta;    // in
    std::vector<double> stretch, dr, rk_i, rk_j, fbond_i, fbond_j;    // out (cache_kernel.h)
  } k_;
};

}    // namespace fastpair
}    // namespace pericrack

#endif
