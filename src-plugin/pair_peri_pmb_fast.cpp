#include "pair_peri_pmb_fast.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "force.h"
#include "lattice.h"
#include "memory.h"
#include "modify.h"
#include "neigh_list.h"
#include "neigh_request.h"
#include "neighbor.h"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstdlib>
#include <limits>

using namespace LAMMPS_NS;

namespace {

constexpr int BOTH = 1 << 30;      // flag bit in a bond entry: apply the bond to both ends
constexpr int JMASK = BOTH - 1;
constexpr int PREFETCH_AHEAD = 4;

// The rows of a later atom: its cached slots start mid-row, where the hardware prefetcher has not
// yet caught on.
inline void prefetch_rows(const double *r0row, const tagint *prow, int n)
{
  const char *pr = reinterpret_cast<const char *>(r0row);
  for (int b = 0; b < n * static_cast<int>(sizeof(double)); b += 64) __builtin_prefetch(pr + b);
  const char *pp = reinterpret_cast<const char *>(prow);
  for (int b = 0; b < n * static_cast<int>(sizeof(tagint)); b += 64) __builtin_prefetch(pp + b);
}

constexpr double DR_ROUNDOFF = 2.2204e-016;    // peri/pmb zeroes |r - r0| below this

// order-independent fingerprint of the bond (a, b): equal sums over the halves seen from the
// lower and from the higher index mean the local-local bonds are intact on both sides
uint64_t bond_hash(tagint a, tagint b)
{
  uint64_t z = static_cast<uint64_t>(a) * 0x9E3779B97F4A7C15ULL ^ static_cast<uint64_t>(b);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

// the peri/pmb partial-volume factor of a bond of reference length r0 near the horizon delta
inline double horizon_scale(double r0, double delta, double half_lc)
{
  const double s = (-1.0 / (2 * half_lc)) * (r0) + (1.0 + ((delta - half_lc) / (2 * half_lc)));
  return std::fabs(r0 - delta) <= half_lc ? s : 1.0;
}

// The bond arithmetic of peri/pmb for the n intact bonds of one atom, in its order of
// operations, over contiguous arrays so that it vectorises (sqrt and three divisions per bond
// dominate). ONE: a single atom type, so kspring and delta are scalars.
template <bool ONE>
inline __attribute__((always_inline)) void bond_body(
    int n, const double *__restrict dx, const double *__restrict dy, const double *__restrict dz,
    const double *__restrict r0, const double *__restrict vfj, const double *__restrict kk,
    const double *__restrict delta, double k1, double delta1, double vfi, double half_lc,
    double *__restrict stretch_out, double *__restrict dr_out, double *__restrict rki_out,
    double *__restrict rkj_out, double *__restrict fi_out, double *__restrict fj_out)
{
#pragma omp simd
  for (int k = 0; k < n; k++) {
    const double K = ONE ? k1 : kk[k];
    const double D = ONE ? delta1 : delta[k];
    const double rsq = dx[k] * dx[k] + dy[k] * dy[k] + dz[k] * dz[k];
    const double r = sqrt(rsq);
    double dr = r - r0[k];
    dr = std::fabs(dr) < DR_ROUNDOFF ? 0.0 : dr;
    const double scale = horizon_scale(r0[k], D, half_lc);
    const double stretch = dr / r0[k];
    const double rki = ((K * vfj[k]) * scale) * stretch;
    const double rkj = ((K * vfi) * scale) * stretch;
    const double rs = r > 0.0 ? r : 1.0;    // r == 0 gives no force, as in peri/pmb
    fi_out[k] = r > 0.0 ? -(rki / rs) : 0.0;
    fj_out[k] = r > 0.0 ? -(rkj / rs) : 0.0;
    stretch_out[k] = stretch;
    dr_out[k] = dr;
    rki_out[k] = rki;
    rkj_out[k] = rkj;
  }
}

// Built for AVX-512 and AVX2 next to the baseline, picked at load time; never contracted into
// FMAs (CMakeLists.txt: -ffp-contract=off), so every lane rounds like the scalar stock code.
#define PERICRACK_BOND_ARGS                                                                    \
  int n, const double *dx, const double *dy, const double *dz, const double *r0,              \
      const double *vfj, const double *kk, const double *delta, double k1, double delta1,      \
      double vfi, double half_lc, double *st, double *dr, double *rki, double *rkj, double *fi, \
      double *fj
__attribute__((target_clones("avx512f", "avx2", "default"))) void bond_kernel_one(PERICRACK_BOND_ARGS)
{
  bond_body<true>(n, dx, dy, dz, r0, vfj, kk, delta, k1, delta1, vfi, half_lc, st, dr, rki, rkj, fi, fj);
}
__attribute__((target_clones("avx512f", "avx2", "default"))) void bond_kernel_any(PERICRACK_BOND_ARGS)
{
  bond_body<false>(n, dx, dy, dz, r0, vfj, kk, delta, k1, delta1, vfi, half_lc, st, dr, rki, rkj, fi, fj);
}
#undef PERICRACK_BOND_ARGS

// The bond arithmetic for one atom type and one vfrac for all atoms (the common case): then
// kspring * vfrac[j] equals kspring * vfrac[i] bit for bit and both halves of a bond get the same
// force factor, so one division by r serves both. Over all cached slots of the atom, broken or
// not (the caller skips broken ones), so that it vectorises without compaction.
__attribute__((target_clones("avx512f", "avx2", "default"))) void uniform_kernel(
    int n, const double *__restrict dx, const double *__restrict dy, const double *__restrict dz,
    const double *__restrict r0, double kv, double delta, double half_lc,
    double *__restrict fb_out, double *__restrict stretch_out, double *__restrict rk_out,
    double *__restrict dr_out)
{
#pragma omp simd
  for (int k = 0; k < n; k++) {
    const double rsq = dx[k] * dx[k] + dy[k] * dy[k] + dz[k] * dz[k];
    const double r = sqrt(rsq);
    double dr = r - r0[k];
    dr = std::fabs(dr) < DR_ROUNDOFF ? 0.0 : dr;
    const double scale = horizon_scale(r0[k], delta, half_lc);
    const double stretch = dr / r0[k];
    const double rk = (kv * scale) * stretch;
    const double rs = r > 0.0 ? r : 1.0;    // r == 0 gives no force, as in peri/pmb
    fb_out[k] = r > 0.0 ? -(rk / rs) : 0.0;
    stretch_out[k] = stretch;
    rk_out[k] = rk;    // for the energy tally
    dr_out[k] = dr;
  }
}

}    // namespace

PairPeriPMBFast::PairPeriPMBFast(LAMMPS *lmp) : PairPeriPMB(lmp)
{
  time_[0] = time_[1] = time_[2] = 0.0;
}

void PairPeriPMBFast::init_style()
{
  if (!atom->peri_flag) error->all(FLERR, "Pair style peri/pmb/fast requires atom style peri");
  if (atom->map_style == Atom::MAP_NONE)
    error->all(FLERR, "Pair style peri/pmb/fast requires an atom map, see atom_modify");
  if (domain->lattice == nullptr || domain->lattice->xlattice != domain->lattice->ylattice ||
      domain->lattice->xlattice != domain->lattice->zlattice)
    error->all(FLERR, "Pair style peri/pmb/fast requires a lattice identical in x, y, and z");

  // the same bond fix as peri/pmb: added on the first init, found again afterwards
  if (ifix_peri == -1) modify->add_fix("PERI_NEIGH all PERI_NEIGH");
  ifix_peri = modify->find_fix_by_style("^PERI_NEIGH");
  if (ifix_peri == -1) error->all(FLERR, "Fix peri neigh does not exist");
  bonds_ = pericrack::PeriBonds::find(lmp);
  if (!bonds_.valid()) error->all(FLERR, "Pair style peri/pmb/fast found no PERI_NEIGH fix");

  lc_ = domain->lattice->xlattice;
  double cutmax = 0.0;
  for (int i = 1; i <= atom->ntypes; i++)
    for (int j = i; j <= atom->ntypes; j++)
      if (setflag[i][j]) cutmax = std::max(cutmax, cut[i][j]);

  // The contact force of a pair uses vfrac of its second atom, so its value depends on the
  // orientation the neighbour list gives the pair. Only with one vfrac for all atoms can the list
  // be cut at the contact range (its own bins orient pairs differently); otherwise use the
  // full-horizon list of peri/pmb and copy the close pairs out of it.
  double vlo = DBL_MAX, vhi = -DBL_MAX, mine[2] = {DBL_MAX, -DBL_MAX}, all[2];
  for (int i = 0; i < atom->nlocal; i++) {
    mine[0] = std::min(mine[0], atom->vfrac[i]);
    mine[1] = std::max(mine[1], -atom->vfrac[i]);
  }
  MPI_Allreduce(mine, all, 2, MPI_DOUBLE, MPI_MIN, world);
  vlo = all[0];
  vhi = -all[1];
  const double contact = std::min(1.35 * lc_, cutmax);
  short_list_ = (vlo == vhi || vlo > vhi) && contact < cutmax;

  const int irq = neighbor->request(this, instance_me);
  if (short_list_) {
    neighbor->requests[irq]->cut = 1;
    neighbor->requests[irq]->cutoff = contact + neighbor->skin;
  }
  have_cache_ = false;
  uniform_ok_ = short_list_ && atom->ntypes == 1 && getenv("PERICRACK_PMB_FAST_GENERIC") == nullptr;
  prefetch_ = getenv("PERICRACK_PMB_FAST_NOPREFETCH") == nullptr;
}

PairPeriPMBFast::~PairPeriPMBFast()
{
  if (getenv("PERICRACK_PMB_FAST_TIMES") && comm->me == 0)
    utils::logmesg(lmp, "peri/pmb/fast times: cache {:.4f} s ({} builds), contact {:.4f} s, bonds {:.4f} s\n",
                   time_[0], nbuilds_, time_[1], time_[2]);
}

bool PairPeriPMBFast::cache_stale() const
{
  return !have_cache_ || neighbor->ago == 0 || atom->nlocal != c_nlocal_ ||
      atom->nghost != c_nghost_ || bonds_.npartner() != c_npartner_ ||
      bonds_.partner() != c_partner_ || bonds_.built() != c_built_;
}

void PairPeriPMBFast::rebuild_cache()
{
  // almost always every local-local bond is intact on both sides or on neither; only if the
  // check fails is the slower classification needed
  nreordered_ = 0;
  if (!cache_pass(true)) {
    nasym_++;
    cache_pass(false);
  }
  if (getenv("PERICRACK_PMB_FAST_TIMES"))
    utils::logmesg(lmp, "peri/pmb/fast cache: {} rows reordered, {} asymmetric builds\n", nreordered_, nasym_);
  rebuild_contacts();
}

// One pass over the partner rows: drops partners this rank cannot see (peri/pmb does the same
// in compute), classifies each intact bond, and records the bonds each atom evaluates. Those sit
// first in its partner row, by increasing index of the other end (slot k of atom i pairs with
// entry boff_[i] + k): a step then reads only those cache lines of the partner and r0 rows, and
// walks x and f upwards. The order of a partner row has no meaning to PERI (a set of IDs), only
// to the rounding of sums over it such as damage/atom. Rows already in that order (every rebuild
// but the first, unless atoms were re-indexed) are only read. With assume_symmetric, returns
// false if some local-local bond turns out intact on one side only.
bool PairPeriPMBFast::cache_pass(bool assume_symmetric)
{
  const int nlocal = atom->nlocal;
  tagint *tag = atom->tag;
  int *npartner = bonds_.npartner();
  tagint **partner = bonds_.partner();
  double **r0 = bonds_.r0();
  boff_.resize(nlocal + 1);

  auto intact_at = [&](int j, tagint t) {
    for (int s = 0; s < npartner[j]; s++)
      if (partner[j][s] == t) return true;
    return false;
  };
  // -1: evaluated from the other end; 0: this half only; BOTH: both halves here
  auto classify = [&](int i, int j) -> int {
    if (j >= nlocal || j == i) return 0;
    if (assume_symmetric) return j > i ? BOTH : -1;
    // a bond cut on one side only is evaluated on its intact side, as peri/pmb does
    const bool other = intact_at(j, tag[i]);
    if (j > i) return other ? BOTH : 0;
    return other ? -1 : 0;
  };

  struct Slot {
    int ent;
    tagint tag;
    double r0;
  };
  std::vector<Slot> own, rest;
  uint64_t hfwd = 0, hrev = 0;
  size_t e = 0;
  if (bent_.size() < bent_.capacity()) bent_.resize(bent_.capacity());
  for (int i = 0; i < nlocal; i++) {
    boff_[i] = static_cast<int>(e);
    const int n = npartner[i];
    if (bent_.size() < e + n) bent_.resize(std::max(e + n, bent_.size() + bent_.size() / 4));
    bool ordered = true, seen_rest = false;
    int prev = -1;
    for (int s = 0; s < n; s++) {
      const tagint t = partner[i][s];
      int j = -1;
      if (t != 0) {
        j = atom->map(t);
        if (j < 0) partner[i][s] = 0;
      }
      if (j < 0) {
        seen_rest = true;
        continue;
      }
      if (j < nlocal && j > i) hfwd += bond_hash(tag[i], tag[j]);
      else if (j < nlocal && j < i) hrev += bond_hash(tag[j], tag[i]);
      const int c = classify(i, j);
      if (c < 0) {
        seen_rest = true;
        continue;
      }
      if (seen_rest || j <= prev) ordered = false;
      prev = j;
      bent_[e++] = j | c;
    }
    if (ordered) continue;
    nreordered_++;
    // reorder the row: evaluated bonds first, by index of the other end
    own.clear();
    rest.clear();
    for (int s = 0; s < n; s++) {
      const tagint t = partner[i][s];
      const int c = t == 0 ? -1 : classify(i, atom->map(t));
      if (c >= 0) own.push_back({atom->map(t) | c, t, r0[i][s]});
      else rest.push_back({0, t, r0[i][s]});
    }
    std::sort(own.begin(), own.end(),
              [](const Slot &a, const Slot &b) { return (a.ent & JMASK) < (b.ent & JMASK); });
    int s = 0;
    for (const Slot &o : own) {
      bent_[boff_[i] + s] = o.ent;
      partner[i][s] = o.tag;
      r0[i][s++] = o.r0;
    }
    for (const Slot &o : rest) {
      partner[i][s] = o.tag;
      r0[i][s++] = o.r0;
    }
  }
  boff_[nlocal] = static_cast<int>(e);
  // sized to what is used plus one row, so that the next pass over the same bonds fits without
  // reallocating (memory_usage reports the capacity)
  const size_t want = e + std::max(1, bonds_.maxpartner());
  if (want > bent_.capacity() || want < bent_.capacity() * 9 / 10) {
    std::vector<int> tight(want);
    std::copy(bent_.begin(), bent_.begin() + e, tight.begin());
    bent_.swap(tight);
  }
  return !assume_symmetric || hfwd == hrev;
}

void PairPeriPMBFast::rebuild_contacts()
{
  const int nlocal = atom->nlocal;
  // contact pairs out of the full-horizon list, kept in its orientation
  if (!short_list_) {
    double **x = atom->x;
    const double reach = 1.35 * lc_ + neighbor->skin;
    const double reach2 = reach * reach;
    coff_.assign(list->inum + 1, 0);
    cj_.clear();
    for (int ii = 0; ii < list->inum; ii++) {
      const int i = list->ilist[ii];
      const int *jl = list->firstneigh[i];
      for (int k = 0; k < list->numneigh[i]; k++) {
        const int j = jl[k] & NEIGHMASK;
        const double dx = x[i][0] - x[j][0], dy = x[i][1] - x[j][1], dz = x[i][2] - x[j][2];
        if (dx * dx + dy * dy + dz * dz < reach2) cj_.push_back(jl[k]);
      }
      coff_[ii + 1] = static_cast<int>(cj_.size());
    }
  }

  const int mp = std::max(1, bonds_.maxpartner());
  for (auto *v : {&kj_, &ks_, &kt_}) v->resize(mp);
  for (auto *v : {&kdx_, &kdy_, &kdz_, &kr0_, &kst_, &kfi_, &kfj_, &kdr_, &kri_, &krj_, &kvj_, &kK_, &kD_}) v->resize(mp);

  have_cache_ = true;
  c_nlocal_ = nlocal;
  c_nghost_ = atom->nghost;
  c_npartner_ = bonds_.npartner();
  c_partner_ = bonds_.partner();
  c_built_ = bonds_.built();
  nbuilds_++;
}

void PairPeriPMBFast::contact_forces(int eflag)
{
  double **f = atom->f;
  double **x = atom->x;
  double **x0 = atom->x0;
  double *vfrac = atom->vfrac;
  int *type = atom->type;
  const int nlocal = atom->nlocal;
  const int newton_pair = force->newton_pair;
  const bool periodic = domain->xperiodic || domain->yperiodic || domain->zperiodic;
  const double dmax = 1.35 * lc_;
  // r < min(0.9 |x0_i - x0_j|, 1.35 lc) needs r^2 below this (with room for rounding)
  const double rsq_skip = dmax * dmax * (1.0 + 1e-10);
  double evdwl = 0.0;

  for (int ii = 0; ii < list->inum; ii++) {
    const int i = list->ilist[ii];
    const int *jl;
    int jn;
    if (short_list_) {
      jl = list->firstneigh[i];
      jn = list->numneigh[i];
    } else {
      jl = cj_.data() + coff_[ii];
      jn = coff_[ii + 1] - coff_[ii];
    }
    const double xi = x[i][0], yi = x[i][1], zi = x[i][2];
    const int itype = type[i];
    for (int k = 0; k < jn; k++) {
      const int j = jl[k] & NEIGHMASK;
      const double delx = xi - x[j][0], dely = yi - x[j][1], delz = zi - x[j][2];
      const double rsq = delx * delx + dely * dely + delz * delz;
      if (rsq >= rsq_skip) continue;
      double delx0 = x0[i][0] - x0[j][0], dely0 = x0[i][1] - x0[j][1], delz0 = x0[i][2] - x0[j][2];
      if (periodic) domain->minimum_image(delx0, dely0, delz0);
      const double rsq0 = delx0 * delx0 + dely0 * dely0 + delz0 * delz0;
      const int jtype = type[j];
      const double r = sqrt(rsq);
      const double d_ij = MIN(0.9 * sqrt(rsq0), 1.35 * lc_);
      if (!(r < d_ij)) continue;
      const double dr = r - d_ij;
      const double rk = (15.0 * kspring[itype][jtype] * vfrac[j]) * (dr / cut[itype][jtype]);
      const double fpair = r > 0.0 ? -(rk / r) : 0.0;
      f[i][0] += delx * fpair;
      f[i][1] += dely * fpair;
      f[i][2] += delz * fpair;
      if (newton_pair || j < nlocal) {
        f[j][0] -= delx * fpair;
        f[j][1] -= dely * fpair;
        f[j][2] -= delz * fpair;
      }
      if (eflag) evdwl = 0.5 * rk * dr;
      if (evflag) ev_tally(i, j, nlocal, newton_pair, evdwl, 0.0, fpair * vfrac[i], delx, dely, delz);
    }
  }
}

// the other half of a bond that breaks: j's slot holding i
void PairPeriPMBFast::break_reverse(int j, tagint itag)
{
  const int n = bonds_.npartner()[j];
  tagint *p = bonds_.partner()[j];
  for (int s = 0; s < n; s++)
    if (p[s] == itag) p[s] = 0;
}

void PairPeriPMBFast::compute(int eflag, int vflag)
{
  ev_init(eflag, vflag);
  double t0 = MPI_Wtime();
  if (cache_stale()) rebuild_cache();
  double t1 = MPI_Wtime();
  contact_forces(eflag);
  double t2 = MPI_Wtime();
  time_[0] += t1 - t0;
  time_[1] += t2 - t1;

  if (atom->nmax > nmax) {
    memory->destroy(s0_new);
    nmax = atom->nmax;
    memory->create(s0_new, nmax, "pair:s0_new");
  }

  // per type pair coefficients, flat
  const int ntypes = atom->ntypes, nt1 = ntypes + 1;
  for (auto *v : {&ktab_k_, &ktab_d_, &ktab_s00_, &ktab_a_}) v->resize(nt1 * nt1);
  for (int a = 1; a <= ntypes; a++)
    for (int b = 1; b <= ntypes; b++) {
      ktab_k_[a * nt1 + b] = kspring[a][b];
      ktab_d_[a * nt1 + b] = cut[a][b];
      ktab_s00_[a * nt1 + b] = s00[a][b];
      ktab_a_[a * nt1 + b] = alpha[a][b];
    }

  // s0 of this step is the max over the bonds intact at its start; -inf marks "none yet"
  const int nlocal = atom->nlocal;
  for (int i = 0; i < nlocal; i++) s0_new[i] = -std::numeric_limits<double>::infinity();

  if (domain->xperiodic || domain->yperiodic || domain->zperiodic) bond_forces<true>(eflag);
  else if (!uniform_ok_ || (evflag && num_tally_compute > 0)) bond_forces<false>(eflag);
  else if (evflag) bond_forces_uniform<true>(eflag);
  else bond_forces_uniform<false>(eflag);

  double *s0 = atom->s0;
  for (int i = 0; i < nlocal; i++) s0[i] = std::isinf(s0_new[i]) ? DBL_MAX : s0_new[i];
  time_[2] += MPI_Wtime() - t2;
}

template <bool PERIODIC> void PairPeriPMBFast::bond_forces(int eflag)
{
  // flat views of LAMMPS' contiguous per-atom arrays: one load less per access than x[j][0]
  const double *xb = atom->x[0];
  double *fb = atom->f[0];
  const double *vfrac = atom->vfrac;
  const double *s0 = atom->s0;
  const int *type = atom->type;
  const tagint *tag = atom->tag;
  const int nlocal = atom->nlocal;
  const int nt1 = atom->ntypes + 1;
  const bool one = atom->ntypes == 1;
  tagint **partner = bonds_.partner();
  double **r0 = bonds_.r0();
  const double half_lc = 0.5 * lc_;
  const double *tk = ktab_k_.data(), *td = ktab_d_.data();
  const double *ts00 = ktab_s00_.data(), *ta = ktab_a_.data();
  const double k1 = tk[nt1 + 1], d1 = td[nt1 + 1], s001 = ts00[nt1 + 1], a1 = ta[nt1 + 1];
  const int *bent = bent_.data();

  int *kj = kj_.data(), *ks = ks_.data(), *kt = kt_.data();
  double *kdx = kdx_.data(), *kdy = kdy_.data(), *kdz = kdz_.data(), *kr0 = kr0_.data();
  double *kst = kst_.data(), *kfi = kfi_.data(), *kfj = kfj_.data(), *kdr = kdr_.data();
  double *kri = kri_.data(), *krj = krj_.data();
  double *kvj = kvj_.data(), *kK = kK_.data(), *kD = kD_.data();

  for (int i = 0; i < nlocal; i++) {
    const int e0 = boff_[i];
    if (e0 == boff_[i + 1]) continue;
    const double xi = xb[3 * i], yi = xb[3 * i + 1], zi = xb[3 * i + 2];
    const int itype = type[i];
    tagint *prow = partner[i];
    const double *r0row = r0[i];

    if (prefetch_ && i + PREFETCH_AHEAD < nlocal) {
      const int ia = i + PREFETCH_AHEAD;
      prefetch_rows(r0[ia], partner[ia], boff_[ia + 1] - boff_[ia]);
    }

    // gather the cached bonds of i still intact (its first slots, see rebuild_cache)
    int n = 0;
    const int nown = boff_[i + 1] - e0;
    const int *erow = bent + e0;
    for (int s = 0; s < nown; s++) {
      if (prow[s] == 0) continue;
      const int ent = erow[s];
      const int j = ent & JMASK;
      double dx = xi - xb[3 * j], dy = yi - xb[3 * j + 1], dz = zi - xb[3 * j + 2];
      if (PERIODIC) domain->minimum_image(dx, dy, dz);
      kj[n] = ent;
      ks[n] = s;
      kdx[n] = dx;
      kdy[n] = dy;
      kdz[n] = dz;
      kr0[n] = r0row[s];
      kvj[n] = vfrac[j];
      if (!one) {
        kt[n] = itype * nt1 + type[j];
        kK[n] = tk[kt[n]];
        kD[n] = td[kt[n]];
      }
      n++;
    }
    if (n == 0) continue;

    (one ? bond_kernel_one : bond_kernel_any)(n, kdx, kdy, kdz, kr0, kvj, kK, kD, k1, d1, vfrac[i],
                                              half_lc, kst, kdr, kri, krj, kfi, kfj);

    // apply, break, and update s0
    double fx = 0.0, fy = 0.0, fz = 0.0, s0i = s0_new[i];
    const double s0_i = s0[i];
    for (int k = 0; k < n; k++) {
      const int j = kj[k] & JMASK;
      const bool both = kj[k] & BOTH;
      const double fbi = kfi[k];
      fx += kdx[k] * fbi;
      fy += kdy[k] * fbi;
      fz += kdz[k] * fbi;
      const double stretch = kst[k];
      const double s0n = one ? s001 - (a1 * stretch) : ts00[kt[k]] - (ta[kt[k]] * stretch);
      s0i = std::max(s0i, s0n);
      if (both) {
        const double fbj = kfj[k];
        fb[3 * j] -= kdx[k] * fbj;
        fb[3 * j + 1] -= kdy[k] * fbj;
        fb[3 * j + 2] -= kdz[k] * fbj;
        s0_new[j] = std::max(s0_new[j], s0n);
      }
      if (evflag) {
        // tallied as peri/pmb does for each half: newton off, I-I, factor 1/2
        const double ei = eflag ? 0.5 * kri[k] * kdr[k] : 0.0;
        ev_tally(i, i, nlocal, 0, 0.5 * ei, 0.0, 0.5 * fbi * vfrac[i], kdx[k], kdy[k], kdz[k]);
        if (both) {
          const double ej = eflag ? 0.5 * krj[k] * kdr[k] : 0.0;
          ev_tally(j, j, nlocal, 0, 0.5 * ej, 0.0, 0.5 * kfj[k] * vfrac[j], kdx[k], kdy[k], kdz[k]);
        }
      }
      // s0 of the previous step at both ends
      if (stretch > MIN(s0_i, s0[j])) {
        prow[ks[k]] = 0;
        if (both) break_reverse(j, tag[i]);
      }
    }
    fb[3 * i] += fx;
    fb[3 * i + 1] += fy;
    fb[3 * i + 2] += fz;
    s0_new[i] = s0i;
  }
}

// the common case: one type, one vfrac, no periodic images (see uniform_kernel)
template <bool EV> void PairPeriPMBFast::bond_forces_uniform(int eflag)
{
  const int nlocal = atom->nlocal;
  if (nlocal == 0) return;
  const int nt1 = atom->ntypes + 1;
  const double *xb = atom->x[0];
  double *fb = atom->f[0];
  const double *s0 = atom->s0;
  const tagint *tag = atom->tag;
  tagint **partner = bonds_.partner();
  double **r0 = bonds_.r0();
  const double kv = kspring[1][1] * atom->vfrac[0];    // = kspring * vfrac[j] for every j
  const double delta = ktab_d_[nt1 + 1], s001 = ktab_s00_[nt1 + 1], a1 = ktab_a_[nt1 + 1];
  const double half_lc = 0.5 * lc_;
  const bool alpha0 = a1 == 0.0;
  const int *bent = bent_.data();
  double *kdx = kdx_.data(), *kdy = kdy_.data(), *kdz = kdz_.data();
  double *kfb = kfi_.data(), *kst = kst_.data(), *krk = kri_.data(), *kdr = kdr_.data();
  const double vf = atom->vfrac[0];
  // energy and virial of one half of a bond at local atom a, as peri/pmb tallies it:
  // ev_tally(a, a, nlocal, newton off, evdwl/2, 0, fbond*vfrac/2, del), summed here
  double e_acc = 0.0, v_acc[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
  auto tally_half = [&](int a, double earg, double fpair, double dx, double dy, double dz) {
    if (eflag_global) {
      e_acc += 0.5 * earg;
      e_acc += 0.5 * earg;
    }
    if (eflag_atom) {
      eatom[a] += 0.5 * earg;
      eatom[a] += 0.5 * earg;
    }
    if (vflag_either) {
      const double v[6] = {dx * dx * fpair, dy * dy * fpair, dz * dz * fpair,
                           dx * dy * fpair, dx * dz * fpair, dy * dz * fpair};
      for (int c = 0; c < 6; c++) {
        if (vflag_global) {
          v_acc[c] += 0.5 * v[c];
          v_acc[c] += 0.5 * v[c];
        }
        if (vflag_atom) {
          vatom[a][c] += 0.5 * v[c];
          vatom[a][c] += 0.5 * v[c];
        }
      }
    }
  };

  for (int i = 0; i < nlocal; i++) {
    const int e0 = boff_[i], n = boff_[i + 1] - e0;
    if (n == 0) continue;
    if (prefetch_ && i + PREFETCH_AHEAD < nlocal) {
      const int ia = i + PREFETCH_AHEAD;
      prefetch_rows(r0[ia], partner[ia], boff_[ia + 1] - boff_[ia]);
    }
    const double xi = xb[3 * i], yi = xb[3 * i + 1], zi = xb[3 * i + 2];
    const int *erow = bent + e0;
    tagint *prow = partner[i];
    for (int k = 0; k < n; k++) {
      const int j = erow[k] & JMASK;
      kdx[k] = xi - xb[3 * j];
      kdy[k] = yi - xb[3 * j + 1];
      kdz[k] = zi - xb[3 * j + 2];
    }
    uniform_kernel(n, kdx, kdy, kdz, r0[i], kv, delta, half_lc, kfb, kst, krk, kdr);

    // two partial sums per component, so that the adds into them do not wait on each other
    double fx[2] = {0.0, 0.0}, fy[2] = {0.0, 0.0}, fz[2] = {0.0, 0.0};
    double s0i = s0_new[i];
    const double s0_i = s0[i];
    for (int k = 0; k < n; k++) {
      if (prow[k] == 0) continue;
      const int ent = erow[k], j = ent & JMASK;
      const double f1 = kfb[k];
      const double ddx = kdx[k] * f1, ddy = kdy[k] * f1, ddz = kdz[k] * f1;
      fx[k & 1] += ddx;
      fy[k & 1] += ddy;
      fz[k & 1] += ddz;
      const double stretch = kst[k];
      // with alpha = 0 every candidate is s00 itself: no max needed
      const double cand = alpha0 ? s001 : s001 - (a1 * stretch);
      s0i = s0i > cand ? s0i : cand;
      if (ent & BOTH) {
        fb[3 * j] -= ddx;
        fb[3 * j + 1] -= ddy;
        fb[3 * j + 2] -= ddz;
        if (alpha0) s0_new[j] = s001;
        else s0_new[j] = s0_new[j] > cand ? s0_new[j] : cand;
      }
      if (EV) {
        // one vfrac: both halves carry the same energy and virial
        const double evdwl = eflag ? 0.5 * krk[k] * kdr[k] : 0.0;
        tally_half(i, 0.5 * evdwl, 0.5 * f1 * vf, kdx[k], kdy[k], kdz[k]);
        if (ent & BOTH) tally_half(j, 0.5 * evdwl, 0.5 * f1 * vf, kdx[k], kdy[k], kdz[k]);
      }
      if (stretch > MIN(s0_i, s0[j])) {
        prow[k] = 0;
        if (ent & BOTH) break_reverse(j, tag[i]);
      }
    }
    fb[3 * i] += fx[0] + fx[1];
    fb[3 * i + 1] += fy[0] + fy[1];
    fb[3 * i + 2] += fz[0] + fz[1];
    s0_new[i] = s0i;
  }
  if (EV) {
    eng_vdwl += e_acc;
    for (int c = 0; c < 6; c++) virial[c] += v_acc[c];
  }
}

double PairPeriPMBFast::memory_usage()
{
  double bytes = PairPeriPMB::memory_usage();
  bytes += (double) boff_.capacity() * sizeof(int) + (double) bent_.capacity() * sizeof(int);
  bytes += (double) (coff_.capacity() + cj_.capacity()) * sizeof(int);
  bytes += (double) kj_.capacity() * (3 * sizeof(int) + 13 * sizeof(double));
  return bytes;
}
