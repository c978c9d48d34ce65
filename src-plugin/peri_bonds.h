// The one place that touches the internals of LAMMPS' PERI package.
//
// FixPeriNeigh keeps the bond families in protected members and grants access only to a fixed
// list of friend classes. PeriBonds reaches them through pointers-to-member taken in a derived
// class (legal C++, no copy of PERI code, no layout assumptions beyond the header).
#ifndef PERICRACK_PERI_BONDS_H
#define PERICRACK_PERI_BONDS_H

#include "lmptype.h"

namespace LAMMPS_NS {
class LAMMPS;
class FixPeriNeigh;
class Pair;
}    // namespace LAMMPS_NS

namespace pericrack {

class PeriBonds {
 public:
  // Finds the PERI_NEIGH fix that the peri pair styles add during init(); nullptr when absent.
  static PeriBonds find(LAMMPS_NS::LAMMPS *lmp);

  PeriBonds() : lmp_(nullptr), fix_(nullptr) {}
  bool valid() const { return fix_ != nullptr; }
  bool built() const;                     // bond families exist (first run set up, or restart)
  void build(int vflag);                  // build them now, as FixPeriNeigh::setup() would
  int *npartner() const;                  // per local atom
  LAMMPS_NS::tagint **partner() const;    // global IDs, 0 = broken
  double **r0() const;                    // reference bond lengths
  double *vinter() const;                 // sum of partner volumes (denominator of damage/atom)
  int maxpartner() const;
  // Sum of the volumes of atom i's intact partners (the numerator of damage/atom).
  double intact_volume(int i) const;

 private:
  PeriBonds(LAMMPS_NS::LAMMPS *lmp, LAMMPS_NS::FixPeriNeigh *fix) : lmp_(lmp), fix_(fix) {}
  LAMMPS_NS::LAMMPS *lmp_;
  LAMMPS_NS::FixPeriNeigh *fix_;
};

// The per-type-pair coefficients of pair_style peri/pmb and the styles derived from it
// (peri/pmb/omp, peri/pmb/fast); both null when `pair` is not one of them.
struct PmbCoeffs {
  double **kspring = nullptr;    // micromodulus c
  double **cut = nullptr;        // horizon delta
};
PmbCoeffs pmb_coeffs(LAMMPS_NS::Pair *pair);

}    // namespace pericrack

#endif
