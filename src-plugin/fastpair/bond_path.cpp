#include "fastpair/bond_path.h"

#include "pmb/pmb.h"

#include "atom.h"

#include <cfloat>
#include <cmath>
#include <limits>

namespace pericrack {
namespace fastpair {

int AtomView::map(LAMMPS_NS::tagint t) const { return atom->map(t); }

AtomView atom_view(LAMMPS_NS::Atom *atom)
{
  AtomView a;
  a.nlocal = atom->nlocal;
  a.nghost = atom->nghost;
  a.ntypes = atom->ntypes;
  a.x = atom->x;
  a.x0 = atom->x0;
  a.f = atom->f;
  a.vfrac = atom->vfrac;
  a.s0 = atom->s0;
  a.smin = pericrack::atom_smin(atom);
  a.type = atom->type;
  a.tag = atom->tag;
  a.atom = atom;
  return a;
}

void ThresholdState::begin(const AtomView &a, double *next, bool generic, double type_s00, double type_alpha)
{
  const double inf = std::numeric_limits<double>::infinity();
  s0_next = next;
  for (int i = 0; i < a.nlocal; i++) s0_next[i] = -inf;
  type_s00_ = type_s00;
  type_alpha_ = type_alpha;
  smin_lean_ = pericrack::host_smin_rule && !generic;
  s0_now = a.s0;
  s00 = type_s00;
  alpha = type_alpha;
  if (smin_lean_) {
    thr_.resize(a.nall());
    for (int k = 0; k < a.nall(); k++) thr_[k] = pmb::threshold_candidate(type_s00, type_alpha, a.smin[k]);
    s0_now = thr_.data();
    s00 = 0.0;
    alpha = 1.0;
  }
  if (pericrack::host_smin_rule && generic) smin_next.assign(a.nlocal, inf);
}

void ThresholdState::finish(const AtomView &a) const
{
  double *s0 = a.s0, *smin = a.smin;
  for (int i = 0; i < a.nlocal; i++) {
    const bool none = std::isinf(s0_next[i]);
    if (smin_lean_) {
      smin[i] = none ? -DBL_MAX : 0.0 - s0_next[i];
      s0[i] = none ? DBL_MAX : pmb::threshold_candidate(type_s00_, type_alpha_, smin[i]);
    } else {
      s0[i] = none ? DBL_MAX : s0_next[i];
      if (smin) smin[i] = std::isinf(smin_next[i]) ? -DBL_MAX : smin_next[i];
    }
  }
}

}    // namespace fastpair
}    // namespace pericrack
