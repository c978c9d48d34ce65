#include "peri_bonds.h"

#include "atom.h"
#include "fix_peri_neigh.h"
#include "lammps.h"
#include "modify.h"
#include "pair_peri_pmb.h"

using namespace LAMMPS_NS;

namespace pericrack {

namespace {

// A derived class may name protected members of its base; the pointers-to-member it hands out
// then apply to any FixPeriNeigh object.
struct Access : FixPeriNeigh {
  static int FixPeriNeigh::*ptr_first() { return &Access::first; }
  static int FixPeriNeigh::*ptr_maxpartner() { return &Access::maxpartner; }
  static int *FixPeriNeigh::*ptr_npartner() { return &Access::npartner; }
  static tagint **FixPeriNeigh::*ptr_partner() { return &Access::partner; }
  static double **FixPeriNeigh::*ptr_r0() { return &Access::r0; }
  static double *FixPeriNeigh::*ptr_vinter() { return &Access::vinter; }
};

struct PmbAccess : PairPeriPMB {
  static double **PairPeriPMB::*ptr_kspring() { return &PmbAccess::kspring; }
  static double **PairPeriPMB::*ptr_cut() { return &PmbAccess::cut; }
};

}    // namespace

PmbCoeffs pmb_coeffs(Pair *pair)
{
  PmbCoeffs c;
  auto *pmb = dynamic_cast<PairPeriPMB *>(pair);
  if (pmb == nullptr) return c;
  c.kspring = pmb->*PmbAccess::ptr_kspring();
  c.cut = pmb->*PmbAccess::ptr_cut();
  return c;
}

PeriBonds PeriBonds::find(LAMMPS *lmp)
{
  const int ifix = lmp->modify->find_fix_by_style("^PERI_NEIGH");
  if (ifix < 0) return PeriBonds(lmp, nullptr);
  return PeriBonds(lmp, dynamic_cast<FixPeriNeigh *>(lmp->modify->fix[ifix]));
}

bool PeriBonds::built() const { return fix_->*Access::ptr_first() == 0; }
void PeriBonds::build(int vflag) { fix_->setup(vflag); }
int *PeriBonds::npartner() const { return fix_->*Access::ptr_npartner(); }
tagint **PeriBonds::partner() const { return fix_->*Access::ptr_partner(); }
double **PeriBonds::r0() const { return fix_->*Access::ptr_r0(); }
double *PeriBonds::vinter() const { return fix_->*Access::ptr_vinter(); }
int PeriBonds::maxpartner() const { return fix_->*Access::ptr_maxpartner(); }

double PeriBonds::intact_volume(int i) const
{
  const int n = npartner()[i];
  const tagint *p = partner()[i];
  const double *vfrac = lmp_->atom->vfrac;
  double sum = 0.0;
  for (int jj = 0; jj < n; jj++) {
    if (p[jj] == 0) continue;
    const int j = lmp_->atom->map(p[jj]);
    if (j >= 0) sum += vfrac[j];
  }
  return sum;
}

}    // namespace pericrack
