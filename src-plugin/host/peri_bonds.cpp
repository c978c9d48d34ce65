#include "host/peri_bonds.h"

#include "atom.h"
#include "comm.h"

#include <cmath>
#include "domain.h"
#include "error.h"
#include "force.h"
#include "fix_peri_neigh.h"
#include "lammps.h"
#include "modify.h"
#include "neigh_request.h"
#include "neighbor.h"
#include "pair_peri_eps.h"
#include "pair_peri_lps.h"
#include "pair_peri_pmb.h"
#include "pair_peri_ves.h"
#include "lattice.h"
#include "lps/lps.h"
#include "region.h"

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
  static double *FixPeriNeigh::*ptr_wvolume() { return &Access::wvolume; }
  static int FixPeriNeigh::*ptr_is_pmb() { return &Access::isPMB; }
  static int FixPeriNeigh::*ptr_is_lps() { return &Access::isLPS; }
};

// the coefficients live in PairPeriPMB (29Sep2021) or in its base PairPeri (newer hosts): named
// through PairPeriPMB either way
struct PmbAccess : PairPeriPMB {
  static double **PairPeriPMB::*ptr_kspring() { return &PmbAccess::kspring; }
  static double **PairPeriPMB::*ptr_cut() { return &PmbAccess::cut; }
  static double **PairPeriPMB::*ptr_s00() { return &PmbAccess::s00; }
  static double **PairPeriPMB::*ptr_alpha() { return &PmbAccess::alpha; }
#if PERICRACK_HOST_NEW_API
  static FixPeriNeigh *PairPeriPMB::*ptr_fix() { return &PmbAccess::fix_peri_neigh; }
#else
  static int PairPeriPMB::*ptr_ifix() { return &PmbAccess::ifix_peri; }
#endif
};

// the same for PairPeriLPS (its own members on 29Sep2021, PairPeri's on newer hosts)
struct LpsAccess : PairPeriLPS {
  static double **PairPeriLPS::*ptr_bulk() { return &LpsAccess::bulkmodulus; }
  static double **PairPeriLPS::*ptr_shear() { return &LpsAccess::shearmodulus; }
  static double **PairPeriLPS::*ptr_cut() { return &LpsAccess::cut; }
  static double **PairPeriLPS::*ptr_s00() { return &LpsAccess::s00; }
  static double **PairPeriLPS::*ptr_alpha() { return &LpsAccess::alpha; }
};

// the first PERI_NEIGH (or PERI_NEIGH_OMP) fix, nullptr when none
FixPeriNeigh *find_peri_neigh(LAMMPS *lmp)
{
#if PERICRACK_HOST_NEW_API
  for (Fix *f : lmp->modify->get_fix_by_style("^PERI_NEIGH"))
    if (auto *p = dynamic_cast<FixPeriNeigh *>(f)) return p;
  return nullptr;
#else
  const int ifix = lmp->modify->find_fix_by_style("^PERI_NEIGH");
  return ifix < 0 ? nullptr : dynamic_cast<FixPeriNeigh *>(lmp->modify->fix[ifix]);
#endif
}

}    // namespace

PmbCoeffs pmb_coeffs(Pair *pair)
{
  PmbCoeffs c;
  auto *pmb = dynamic_cast<PairPeriPMB *>(pair);
  if (pmb == nullptr) return c;
  c.kspring = pmb->*PmbAccess::ptr_kspring();
  c.cut = pmb->*PmbAccess::ptr_cut();
  c.s00 = pmb->*PmbAccess::ptr_s00();
  c.alpha = pmb->*PmbAccess::ptr_alpha();
  return c;
}

bool state_based(Pair *pair)
{
  return dynamic_cast<PairPeriLPS *>(pair) != nullptr || dynamic_cast<PairPeriVES *>(pair) != nullptr ||
      dynamic_cast<PairPeriEPS *>(pair) != nullptr;
}

LpsCoeffs lps_coeffs(Pair *pair)
{
  LpsCoeffs c;
  auto *lps = dynamic_cast<PairPeriLPS *>(pair);
  if (lps == nullptr) return c;
  c.bulk = lps->*LpsAccess::ptr_bulk();
  c.shear = lps->*LpsAccess::ptr_shear();
  c.cut = lps->*LpsAccess::ptr_cut();
  c.s00 = lps->*LpsAccess::ptr_s00();
  c.alpha = lps->*LpsAccess::ptr_alpha();
  return c;
}

void init_peri_neigh(LAMMPS *lmp, Pair *pair)
{
  auto *pmb = dynamic_cast<PairPeriPMB *>(pair);
  if (pmb == nullptr) lmp->error->all(FLERR, "pericrack: init_peri_neigh needs a peri/pmb pair style");
#if PERICRACK_HOST_NEW_API
  FixPeriNeigh *&fix = pmb->*PmbAccess::ptr_fix();
  if (fix == nullptr) fix = dynamic_cast<FixPeriNeigh *>(lmp->modify->add_fix("PERI_NEIGH all PERI_NEIGH"));
#else
  int &ifix = pmb->*PmbAccess::ptr_ifix();
  if (ifix == -1) lmp->modify->add_fix("PERI_NEIGH all PERI_NEIGH");
  ifix = lmp->modify->find_fix_by_style("^PERI_NEIGH");
#endif
  if (find_peri_neigh(lmp) == nullptr) lmp->error->all(FLERR, "Fix peri neigh does not exist");
}

bool request_pair_list(LAMMPS *lmp, Pair *pair, int instance_me, double cutoff)
{
  Neighbor *neighbor = lmp->neighbor;
#if PERICRACK_HOST_NEW_API
  (void) instance_me;
  NeighRequest *rq = neighbor->add_request(pair);
  rq->set_id(0);
  if (cutoff <= 0.0) return true;
#if PERICRACK_HOST_REQ_CUTNEIGHMIN
  rq->set_cutoff(cutoff);    // the host adds the skin
  // a custom cutoff is kept only when it exceeds the smallest cutoff of all requests
  NeighRequest *shorter = neighbor->add_request(pair, NeighConst::REQ_OCCASIONAL);
  shorter->set_cutoff(0.5 * cutoff);
  shorter->set_id(1);
  return true;
#else
  return false;    // below the pair cutoff the host would drop it
#endif
#else
  const int irq = neighbor->request(pair, instance_me);
  if (cutoff > 0.0) {
    neighbor->requests[irq]->cut = 1;
    neighbor->requests[irq]->cutoff = cutoff + neighbor->skin;
  }
  return true;
#endif
}

void forward_comm(LAMMPS *lmp, Fix *fix)
{
#if PERICRACK_HOST_NEW_API
  lmp->comm->forward_comm(fix);
#else
  lmp->comm->forward_comm_fix(fix);
#endif
}

void forward_comm(LAMMPS *lmp, Pair *pair)
{
#if PERICRACK_HOST_NEW_API
  lmp->comm->forward_comm(pair);
#else
  lmp->comm->forward_comm_pair(pair);
#endif
}

Region *find_region(LAMMPS *lmp, const std::string &id)
{
#if PERICRACK_HOST_NEW_API
  return lmp->domain->get_region_by_id(id);
#else
  const int ir = lmp->domain->find_region(id);
  return ir < 0 ? nullptr : lmp->domain->regions[ir];
#endif
}

double *atom_smin(Atom *atom)
{
#if PERICRACK_HOST_SMIN_RULE
  return atom->smin;
#else
  (void) atom;
  return nullptr;
#endif
}

PeriBonds PeriBonds::find(LAMMPS *lmp) { return PeriBonds(lmp, find_peri_neigh(lmp)); }

bool PeriBonds::built() const { return fix_->*Access::ptr_first() == 0; }
void PeriBonds::build(int vflag) { fix_->setup(vflag); }
BondRows PeriBonds::rows() const
{
  BondRows r;
  r.npartner_ = fix_->*Access::ptr_npartner();
  r.partner_ = fix_->*Access::ptr_partner();
  r.r0_ = fix_->*Access::ptr_r0();
  return r;
}
int PeriBonds::max_row() const { return fix_->*Access::ptr_maxpartner(); }
int PeriBonds::map(tagint tag) const { return lmp_->atom->map(tag); }

void PeriBonds::break_bond(int i, int s) const
{
  const BondRows r = rows();
  const tagint jtag = r.tag(i, s);
  r.break_entry(i, s);
  const int j = map(jtag);
  if (j >= 0 && j < lmp_->atom->nlocal) r.break_reverse(j, lmp_->atom->tag[i]);
}

double PeriBonds::intact_volume(int i) const
{
  const double *vfrac = lmp_->atom->vfrac;
  double sum = 0.0;
  each_intact(i, [&](int, int j, double) {
    if (j >= 0) sum += vfrac[j];
  });
  return sum;
}

void PeriBonds::prepare(int vflag, const char *style)
{
  if (!built()) build(vflag);
  check_ids(style);
}

void PeriBonds::check_ids(const char *style) const
{
  Atom *atom = lmp_->atom;
  Domain *domain = lmp_->domain;
  const bool periodic = domain->xperiodic || domain->yperiodic || domain->zperiodic;
  double **x0 = atom->x0;
  bigint mine = 0, all = 0;
  for (int i = 0; i < atom->nlocal; i++)
    each_intact(i, [&](int, int j, double r0) {
      if (j < 0) return;
      double d[3] = {x0[i][0] - x0[j][0], x0[i][1] - x0[j][1], x0[i][2] - x0[j][2]};
      if (periodic) minimum_image(domain, d[0], d[1], d[2]);
      const double r = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
      if (!(std::fabs(r - r0) <= 1e-6 * r0)) mine++;
    });
  MPI_Allreduce(&mine, &all, 1, MPI_LMP_BIGINT, MPI_SUM, lmp_->world);
  if (all > 0)
    lmp_->error->all(FLERR, "{}: {} bond entries of PERI's families name atoms at another distance than "
                            "their bond's length: the atom IDs were renumbered after the families were "
                            "built (use delete_atoms ... compress no; do not reset_atoms id)", style, all);
}

double PeriBonds::weighted_volume(int i) const { return (fix_->*Access::ptr_wvolume())[i]; }

void PeriBonds::recompute_weighted_volume() const
{
  Atom *atom = lmp_->atom;
  double **x0 = atom->x0;
  const double *vfrac = atom->vfrac;
  const int *type = atom->type;
  double **cutsq = lmp_->force->pair->cutsq;
  const double half_lc = 0.5 * lmp_->domain->lattice->xlattice;
  double *wvolume = fix_->*Access::ptr_wvolume();
  Domain *domain = lmp_->domain;
  const bool periodic = domain->xperiodic || domain->yperiodic || domain->zperiodic;
  for (int i = 0; i < atom->nlocal; i++) {
    double m = 0.0;
    // the host's sum, the horizon from the squared cutoff, with one difference: the reference
    // vector is taken with the minimum image, as the host's dilatation takes it. The host's own
    // sum at the build takes x0_i - x0_j as it is, so in a periodic dimension a bond across the
    // boundary enters m_i with the length of the box minus its own (m_i of the particles within a
    // horizon of a periodic boundary too large: docs/lps.md)
    each_intact(i, [&](int, int j, double r0) {
      if (j < 0) return;
      double d[3] = {x0[i][0] - x0[j][0], x0[i][1] - x0[j][1], x0[i][2] - x0[j][2]};
      if (periodic) minimum_image(domain, d[0], d[1], d[2]);
      const double rsq0 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
      m += lps::weighted_volume_term(rsq0, r0, vfrac[j], std::sqrt(cutsq[type[i]][type[j]]), half_lc);
    });
    wvolume[i] = m;
  }
  send_weighted_volume();
}

void PeriBonds::sum_as_lps() const
{
  fix_->*Access::ptr_is_pmb() = 0;
  fix_->*Access::ptr_is_lps() = 1;
}

const double *PeriBonds::weighted_volumes() const { return fix_->*Access::ptr_wvolume(); }
void PeriBonds::send_weighted_volume() const { forward_comm(lmp_, fix_); }

double PeriBonds::partner_volume(int i) const { return (fix_->*Access::ptr_vinter())[i]; }
void PeriBonds::set_partner_volume(int i, double v) const { (fix_->*Access::ptr_vinter())[i] = v; }

}    // namespace pericrack
