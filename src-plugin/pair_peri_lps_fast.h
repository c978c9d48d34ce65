// pair_style peri/lps/fast: the physics of LAMMPS' peri/lps, with each partner and each bond's
// influence looked up once per re-neighbouring instead of at every bond of every step.
//
// Reuses PairPeriLPS's coefficients, init_one, single(), restart and the forward communication
// of the dilatation; replaces compute(). The bonds are evaluated by fastpair::LpsPath in the order
// and the arithmetic of peri/lps, the contact by fastpair::ContactScan; see
// docs/reference/pair_peri_lps_fast.md.
#ifndef PERICRACK_PAIR_PERI_LPS_FAST_H
#define PERICRACK_PAIR_PERI_LPS_FAST_H

#include "pair_peri_lps.h"
#include "fastpair/contact_scan.h"
#include "fastpair/lps_path.h"
#include "host/peri_bonds.h"

namespace LAMMPS_NS {

class PairPeriLPSFast : public PairPeriLPS {
 public:
  PairPeriLPSFast(class LAMMPS *);
  void compute(int, int) override;
  void settings(int, char **) override;
  void coeff(int, char **) override;
  void init_style() override;
  double memory_usage() override;

  bigint cache_builds() const { return nbuilds_; }

 private:
  bool stale() const;
  void rebuild();

  pericrack::PeriBonds bonds_;
  double lc_ = 0.0;
  pericrack::fastpair::LpsPath bonds_path_;
  pericrack::fastpair::ContactScan contacts_;
  pericrack::fastpair::ContactCoeffs contact_coeffs_;

  // the state the lookups were made for
  bool have_ = false;
  int c_nlocal_ = -1, c_nghost_ = -1;
  pericrack::BondRows c_rows_;
  bool c_built_ = false;
  bigint nbuilds_ = 0;
};

}    // namespace LAMMPS_NS

#endif
