// pair_style peri/pmb/fast: the physics of LAMMPS' peri/pmb, evaluated on a lattice grid of bond slots
// (uniform case) or from a bond cache.
//
// Reuses PairPeriPMB's coefficients, init_one and single(); replaces compute() and the neighbour
// request. This class keeps the keywords, the restart, the choice of path and the step's
// orchestration; the paths are in fastpair/ (grid_path.h, cache_path.h, contact_scan.h: glue to
// LAMMPS' atoms; beneath them the pure kernels and layouts). See docs/reference/pair_peri_pmb_fast.md for the
// design and its exactness argument.
#ifndef PERICRACK_PAIR_PERI_PMB_FAST_H
#define PERICRACK_PAIR_PERI_PMB_FAST_H

#include "pair_peri_pmb.h"
#include "fastpair/bond_path.h"
#include "fastpair/cache_path.h"
#include "fastpair/contact_scan.h"
#include "fastpair/grid_path.h"
#include "host/peri_bonds.h"

namespace LAMMPS_NS {

class PairPeriPMBFast : public PairPeriPMB {
 public:
  PairPeriPMBFast(class LAMMPS *);
  ~PairPeriPMBFast() override;
  void compute(int, int) override;
  void settings(int, char **) override;
  void coeff(int, char **) override;
  void write_restart(FILE *) override;
  void read_restart(FILE *) override;
  void init_style() override;
  void init_list(int id, class NeighList *ptr) override
  {
    if (pericrack::keep_list(id)) list = ptr;
  }
  double memory_usage() override;

  // for tests and the log: how often the cache was rebuilt
  bigint cache_builds() const { return nbuilds_; }

 private:
  bool cache_stale() const;
  void rebuild();
  void log_path();
  const char *precision_name() const;
  pericrack::PmbCoeffs coeffs() const { return {kspring, cut, s00, alpha}; }

  // pair_style keywords (settings): path, precision, and diagnostics
  enum Path { PATH_AUTO = 0, PATH_GRID, PATH_CACHE, PATH_GENERIC };
  int path_ = PATH_AUTO;
  pericrack::fastpair::GridKernel precision_ = pericrack::fastpair::GridKernel::Double;
  bool timing_ = false;      // 'timing yes': cache builds and time per part in the log
  bool prefetch_ = true;     // prefetch later atoms' bond rows ('prefetch no': off)
  pericrack::fastpair::GridPath::Settings grid_set_;    // lookup, classes, block

  pericrack::PeriBonds bonds_;
  double lc_ = 0.0;
  bool short_list_ = false;       // neighbour list cut at the contact range (uniform vfrac only)
  bool trim_contacts_ = false;    // ... which the host cannot cut: copied out of the full one
  bool uniform_ok_ = false;       // one type and one vfrac: the lean path
  bool grid_allowed_ = false;     // init_style: uniform, not periodic, AVX-512, path auto or grid
  bool warned_fallback_ = false;  // path auto: warned that the grid did not fit here

  pericrack::fastpair::GridPath grid_;         // the lattice grid, where it fits
  pericrack::fastpair::CachePath cache_;       // the bond cache, elsewhere
  pericrack::fastpair::ContactScan contacts_;
  pericrack::fastpair::ContactCoeffs contact_coeffs_;
  pericrack::fastpair::ThresholdState thr_;    // the breaking rule of this step

  // state the paths were built for
  bool have_cache_ = false;
  int c_nlocal_ = -1, c_nghost_ = -1;
  pericrack::BondRows c_rows_;
  bool c_built_ = false;
  bigint nbuilds_ = 0;
  double time_[3] = {0.0, 0.0, 0.0};    // cache, contact, bonds (seconds, this rank)
};

}    // namespace LAMMPS_NS

#endif
