#include "pair_peri_pmb_fast.h"

#include "fastpair/bond_cache.h"
#include "fastpair/cache_kernel.h"
#include "fastpair/grid_kernel.h"
#include "fastpair/grid_layout.h"
#include "pmb/pmb.h"
#include "host/style_args.h"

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
#include <climits>
#include <cstdlib>
#include <cstring>
#include <limits>

using namespace LAMMPS_NS;
using namespace pericrack::fastpair;

namespace {

constexpr int PREFETCH_AHEAD = 4;

// The rows of a later atom: its cached slots start mid-row, where the hardware prefetcher has not
// yet caught on.
inline void prefetch_rows(const pericrack::BondRows &rows, int i, int n)
{
  const char *pr = static_cast<const char *>(rows.length_address(i));
  for (int b = 0; b < n * static_cast<int>(sizeof(double)); b += 64) __builtin_prefetch(pr + b);
  const char *pp = static_cast<const char *>(rows.row_address(i));
  for (int b = 0; b < n * static_cast<int>(sizeof(tagint)); b += 64) __builtin_prefetch(pp + b);
}


constexpr int GRID_MARGIN = 8;    // sites beyond this rank's atoms along a split axis

}    // namespace

PairPeriPMBFast::PairPeriPMBFast(LAMMPS *lmp) : PairPeriPMB(lmp)
{
  time_[0] = time_[1] = time_[2] = time_[3] = 0.0;
}

// pair_style peri/pmb/fast [path auto|grid|cache|generic] [precision double|mixed]
//                          [timing yes|no] [prefetch yes|no] [lookup permute|gather]
//                          [classes N] [block N]
void PairPeriPMBFast::settings(int narg, char **arg)
{
  pericrack::KeywordOnce once(lmp, "Pair style peri/pmb/fast");
  path_ = PATH_AUTO;
  precision_ = PREC_DOUBLE;
  timing_ = false;
  prefetch_ = true;
  grid_gather_ = false;
  grid_maxcls_ = G_NCLS;
  block_ = 4096;
  auto value = [&](int iarg) {
    if (iarg + 1 >= narg) error->all(FLERR, "Pair style peri/pmb/fast: keyword {} needs a value", arg[iarg]);
    return arg[iarg + 1];
  };
  auto choice = [&](int iarg, std::initializer_list<const char *> words) {
    const char *v = value(iarg);
    int k = 0;
    std::string list;
    for (const char *w : words) {
      if (strcmp(v, w) == 0) return k;
      list += (k ? ", " : "") + std::string(w);
      k++;
    }
    error->all(FLERR, "Pair style peri/pmb/fast: {} must be one of {}, not {}", arg[iarg], list, v);
    return -1;
  };
  for (int iarg = 0; iarg < narg; iarg += 2) {
    const std::string key = arg[iarg];
    once.see(key);
    if (key == "path") path_ = choice(iarg, {"auto", "grid", "cache", "generic"});
    else if (key == "precision") precision_ = choice(iarg, {"double", "mixed"});
    else if (key == "timing") timing_ = choice(iarg, {"no", "yes"}) == 1;
    else if (key == "prefetch") prefetch_ = choice(iarg, {"no", "yes"}) == 1;
    else if (key == "lookup") grid_gather_ = choice(iarg, {"permute", "gather"}) == 1;
    else if (key == "classes" || key == "block") {
      const int v = utils::inumeric(FLERR, value(iarg), false, lmp);
      if (key == "classes") {
        if (v < 0 || v > G_NCLS)
          error->all(FLERR, "Pair style peri/pmb/fast: classes must be 0 to {}, not {}", G_NCLS, v);
        grid_maxcls_ = v;
      } else {
        if (v < 16 || v % 16)
          error->all(FLERR, "Pair style peri/pmb/fast: block must be a positive multiple of 16, not {}", v);
        block_ = v;
      }
    } else
      error->all(FLERR, "Pair style peri/pmb/fast: unknown keyword {} (path, precision, timing, prefetch, "
                 "lookup, classes, block)", key);
  }
  if (precision_ == PREC_MIXED && (path_ == PATH_CACHE || path_ == PATH_GENERIC))
    error->all(FLERR, "Pair style peri/pmb/fast: precision mixed needs the lattice-grid path (path auto or grid)");
  have_cache_ = false;
}

// peri/pmb's coefficients, then this style's keywords, so that a restart continues on the same
// path and precision
void PairPeriPMBFast::write_restart(FILE *fp)
{
  PairPeriPMB::write_restart(fp);
  const int v[7] = {0x70706d66, path_, precision_, timing_, prefetch_, grid_gather_ | (grid_maxcls_ << 1), block_};
  fwrite(v, sizeof(int), 7, fp);
}

void PairPeriPMBFast::read_restart(FILE *fp)
{
  PairPeriPMB::read_restart(fp);
  int v[7] = {0, 0, 0, 0, 0, 0, 0};
  if (comm->me == 0) utils::sfread(FLERR, v, sizeof(int), 7, fp, nullptr, error);
  MPI_Bcast(v, 7, MPI_INT, 0, world);
  if (v[0] != 0x70706d66)
    error->all(FLERR, "Pair style peri/pmb/fast: the restart file holds no settings of this style "
               "(written by an older pericrack?)");
  path_ = v[1];
  precision_ = v[2];
  timing_ = v[3] != 0;
  prefetch_ = v[4] != 0;
  grid_gather_ = (v[5] & 1) != 0;
  grid_maxcls_ = v[5] >> 1;
  block_ = v[6];
}

// the path and precision this run takes, in the log at init (before the run's thermo output)
void PairPeriPMBFast::log_path()
{
  const bool periodic = domain->xperiodic || domain->yperiodic || domain->zperiodic;
  std::string what;
  if (grid_allowed_)
    what = fmt::format("lattice grid{}, precision {}", path_ == PATH_AUTO ? " (bond cache on a rank where it does not fit)" : "",
                       precision_ == PREC_MIXED ? "mixed (double on steps that sum energy or virial)" : "double");
  else if (uniform_ok_ && !periodic)
    what = "bond cache (one type, one volume), precision double";
  else
    what = "general bond cache (types, volumes or periodic images), precision double";
  if (comm->me == 0) utils::logmesg(lmp, "peri/pmb/fast: {}\n", what);
}

// The coefficients of peri/pmb (c, horizon, s00, alpha), which that style takes as they come: a
// non-positive c, horizon or s00 or a non-finite value gives a body without meaning.
void PairPeriPMBFast::coeff(int narg, char **arg)
{
  if (narg == 6) {
    const char *what[4] = {"micromodulus c", "horizon delta", "critical stretch s00", "alpha"};
    for (int k = 0; k < 4; k++) {
      const double v = utils::numeric(FLERR, arg[2 + k], false, lmp);
      if (!std::isfinite(v) || (k < 3 && !(v > 0.0)))
        error->all(FLERR, "Pair style peri/pmb/fast: {} must be {}, not {}", what[k],
                   k < 3 ? "positive and finite" : "finite", arg[2 + k]);
    }
  }
  PairPeriPMB::coeff(narg, arg);
}

void PairPeriPMBFast::init_style()
{
  if (!atom->peri_flag) error->all(FLERR, "Pair style peri/pmb/fast requires atom style peri");
  if (atom->map_style == Atom::MAP_NONE)
    error->all(FLERR, "Pair style peri/pmb/fast requires an atom map, see atom_modify");
  const std::string why = pericrack::lattice_problem(lmp);
  if (!why.empty()) error->all(FLERR, "Pair style peri/pmb/fast requires {}", why);
  if (domain->lattice->xlattice != domain->lattice->ylattice ||
      domain->lattice->xlattice != domain->lattice->zlattice)
    error->all(FLERR, "Pair style peri/pmb/fast requires a lattice identical in x, y, and z");

  // the same bond fix as peri/pmb: added on the first init, found again afterwards
  pericrack::init_peri_neigh(lmp, this);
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
  // smallest and (as minus the smallest of -vfrac) largest vfrac, in one MPI_MIN reduction
  double mine[2] = {DBL_MAX, DBL_MAX}, all[2];
  for (int i = 0; i < atom->nlocal; i++) {
    mine[0] = std::min(mine[0], atom->vfrac[i]);
    mine[1] = std::min(mine[1], -atom->vfrac[i]);
  }
  MPI_Allreduce(mine, all, 2, MPI_DOUBLE, MPI_MIN, world);
  const double vlo = all[0], vhi = -all[1];
  // two silent ways to a body without meaning: no particle within the horizon of another (no
  // bonds), and volumes that are not those of the lattice (atom_style peri starts every particle
  // at volume 1 until 'set ... volume')
  if (comm->me == 0) {
    if (cutmax < lc_)
      error->warning(FLERR, "Pair style peri/pmb/fast: horizon {} is below the lattice spacing {}: "
                     "particles on the lattice get no bond", cutmax, lc_);
    const double v3 = lc_ * lc_ * lc_;
    if (vlo <= vhi && (vhi > 8.0 * v3 || vlo < v3 / 64.0))
      error->warning(FLERR, "Pair style peri/pmb/fast: particle volumes {} to {} do not fit the "
                     "lattice spacing {} (spacing^3 = {}); forgot 'set ... volume'? (atom_style peri "
                     "starts every particle at volume 1)", vlo, vhi, lc_, v3);
  }
  const double contact = std::min(pericrack::pmb::CONTACT_LC * lc_, cutmax);
  short_list_ = (vlo == vhi || vlo > vhi) && contact < cutmax;

  // where the host cannot cut the list at the contact range, the contact pairs are copied out of
  // the full one on each re-neighbouring (with one vfrac the orientation does not matter)
  trim_contacts_ = !pericrack::request_pair_list(lmp, this, instance_me, short_list_ ? contact : 0.0);
  have_cache_ = false;
  // The host's breaking rule (pericrack::host_smin_rule): the lean paths compare the stretch with
  // the smaller of two per-atom thresholds, which the minimum-stretch rule is too for one type and
  // alpha >= 0 (s00 - alpha * s falls as s grows, also after rounding); else the generic path.
  bool lean_rule = true;
  if (pericrack::host_smin_rule)
    for (int i = 1; i <= atom->ntypes; i++)
      for (int j = i; j <= atom->ntypes; j++)
        if (setflag[i][j] && !(alpha[i][j] >= 0.0)) lean_rule = false;
  uniform_ok_ = short_list_ && lean_rule && atom->ntypes == 1 && path_ != PATH_GENERIC;
  // the lattice path's common reference: the lowest reference position in each axis, and the
  // highest lattice coordinate
  {
    double m[6] = {DBL_MAX, DBL_MAX, DBL_MAX, DBL_MAX, DBL_MAX, DBL_MAX}, g[6];
    for (int i = 0; i < atom->nlocal; i++)
      for (int c = 0; c < 3; c++) {
        m[c] = std::min(m[c], atom->x0[i][c]);
        m[3 + c] = std::min(m[3 + c], -atom->x0[i][c]);
      }
    MPI_Allreduce(m, g, 6, MPI_DOUBLE, MPI_MIN, world);
    for (int c = 0; c < 3; c++) {
      gxref_[c] = g[c];
      gtop_[c] = g[c] <= -g[3 + c] ? static_cast<int>(std::nearbyint((-g[3 + c] - g[c]) / lc_)) : 0;
    }
  }
  release_grid();
  // 'lookup gather' looks r0 classes up by gathers (as with more than 32 per direction);
  // 'classes N' gives up the grid beyond N per direction (tests of the fallback)
  const bool periodic = domain->xperiodic || domain->yperiodic || domain->zperiodic;
  grid_allowed_ = uniform_ok_ && !periodic && (path_ == PATH_AUTO || path_ == PATH_GRID) &&
      grid_kernels_available() && grid_maxcls_ > 0;
  if (path_ == PATH_GRID && !grid_allowed_)
    error->all(FLERR, "Pair style peri/pmb/fast: path grid needs {}",
               !grid_kernels_available() ? "a CPU with AVX-512 (F and VL)"
               : grid_maxcls_ == 0 ? "classes above 0"
               : periodic ? "a box without periodic directions"
               : "one atom type, one particle volume and a bond-breaking rule with alpha >= 0");
  if (precision_ == PREC_MIXED && !grid_allowed_ && comm->me == 0)
    error->warning(FLERR, "Pair style peri/pmb/fast: precision mixed needs the lattice-grid path, which "
                   "this run cannot take ({}): the bonds are evaluated in double precision",
                   !grid_kernels_available() ? "no AVX-512" : periodic ? "periodic box" : "several types or volumes");
  // the mixed kernel tracks the smallest stretch per atom: max(s00 - alpha s) = s00 - alpha min(s)
  for (int i = 1; i <= atom->ntypes; i++)
    for (int j = i; j <= atom->ntypes; j++)
      if (precision_ == PREC_MIXED && setflag[i][j] && !(alpha[i][j] >= 0.0))
        error->all(FLERR, "Pair style peri/pmb/fast: precision mixed needs alpha >= 0, not {}", alpha[i][j]);
  log_path();
}

PairPeriPMBFast::~PairPeriPMBFast()
{
  if (timing_ && comm->me == 0)
    utils::logmesg(lmp, "peri/pmb/fast times: cache {:.4f} s ({} builds), contact {:.4f} s ({} contact forces), "
                   "bonds {:.4f} s (of which the lattice-grid kernels {:.4f} s); lattice-grid steps: {} double, {} "
                   "mixed; {} of the double ones with one threshold for all\n",
                   time_[0], nbuilds_, time_[1], ncontacts_, time_[2], time_[3], nsteps_[0], nsteps_[1], nsteps_[2]);
}

bool PairPeriPMBFast::cache_stale() const
{
  return !have_cache_ || neighbor->ago == 0 || atom->nlocal != c_nlocal_ ||
      atom->nghost != c_nghost_ || !bonds_.rows().same_storage(c_rows_) || bonds_.built() != c_built_;
}

void PairPeriPMBFast::rebuild_cache()
{
  // almost always every local-local bond is intact on both sides or on neither; only if the
  // check fails is the slower classification needed
  cache_.reordered = 0;
  if (grid_allowed_ && grid_update()) {
    if (timing_) utils::logmesg(lmp, "peri/pmb/fast cache: lattice grid updated\n");
    rebuild_contacts();
    return;
  }
  if (grid_allowed_ && build_grid()) {
    // the bond cache of the other paths is not needed
    std::vector<int>().swap(cache_.ent);
    cache_.off.assign(atom->nlocal + 1, 0);
    rebuild_contacts();
    return;
  }
  if (grid_allowed_ && path_ == PATH_AUTO && bonds_.built() && atom->nlocal > 0 && !warned_fallback_) {
    warned_fallback_ = true;
    error->warning(FLERR, "Pair style peri/pmb/fast: the lattice grid does not fit the atoms of rank {} "
                   "(not on the sites of one simple cubic lattice, or more than {} bond lengths in a "
                   "direction): its bonds take the bond cache", comm->me, grid_maxcls_);
  }
  // (before the bond family exists, at the setup of the first run, there are no bonds to lay out)
  if (path_ == PATH_GRID && bonds_.built() && atom->nlocal > 0)
    error->one(FLERR, "Pair style peri/pmb/fast: path grid: the atoms of this rank are not on the sites of one "
               "simple cubic lattice, or a direction has more than {} bond lengths (path auto falls back "
               "to the bond cache)", grid_maxcls_);
  if (!cache_pass(true)) {
    nasym_++;
    cache_pass(false);
  }
  if (timing_)
    utils::logmesg(lmp, "peri/pmb/fast cache: {} rows reordered, {} asymmetric builds\n", cache_.reordered, nasym_);
  rebuild_contacts();
}

// the partner rows into the bond cache (fastpair/bond_cache.h)
bool PairPeriPMBFast::cache_pass(bool assume_symmetric)
{
  return build_bond_cache(atom->nlocal, atom->tag, bonds_.rows(), bonds_.max_row(),
                          [this](tagint t) { return atom->map(t); }, assume_symmetric, cache_);
}

void PairPeriPMBFast::rebuild_contacts()
{
  const int nlocal = atom->nlocal;
  // the contact candidates in the list's orientation, with their reach from the reference
  // positions; out of the full-horizon list only the pairs within contact range plus skin
  double **x = atom->x, **x0 = atom->x0;
  const bool copy = !short_list_ || trim_contacts_;
  const bool periodic = domain->xperiodic || domain->yperiodic || domain->zperiodic;
  const double reach = pericrack::pmb::CONTACT_LC * lc_ + neighbor->skin;
  const double reach2 = reach * reach;
  coff_.assign(list->inum + 1, 0);
  cj_.clear();
  creach_.clear();
  for (int ii = 0; ii < list->inum; ii++) {
    const int i = list->ilist[ii];
    const int *jl = list->firstneigh[i];
    for (int k = 0; k < list->numneigh[i]; k++) {
      const int j = jl[k] & NEIGHMASK;
      if (copy) {
        const double dx = x[i][0] - x[j][0], dy = x[i][1] - x[j][1], dz = x[i][2] - x[j][2];
        if (!(dx * dx + dy * dy + dz * dz < reach2)) continue;
      }
      double dx0 = x0[i][0] - x0[j][0], dy0 = x0[i][1] - x0[j][1], dz0 = x0[i][2] - x0[j][2];
      if (periodic) pericrack::minimum_image(domain, dx0, dy0, dz0);
      cj_.push_back(jl[k]);
      creach_.push_back(pericrack::pmb::contact_reach_rsq(dx0 * dx0 + dy0 * dy0 + dz0 * dz0, lc_));
    }
    coff_[ii + 1] = static_cast<int>(cj_.size());
  }
  if (copy && timing_)
    utils::logmesg(lmp, "peri/pmb/fast contacts: {} candidate pairs copied from the full list\n", cj_.size());

  const int mp = std::max(1, bonds_.max_row());
  for (auto *v : {&kj_, &ks_, &kt_}) v->resize(mp);
  for (auto *v : {&kdx_, &kdy_, &kdz_, &kr0_, &kst_, &kfi_, &kfj_, &kdr_, &kri_, &krj_, &kvj_, &kK_, &kD_}) v->resize(mp);

  classify_contacts();

  have_cache_ = true;
  c_nlocal_ = nlocal;
  c_nghost_ = atom->nghost;
  c_rows_ = bonds_.rows();
  c_built_ = bonds_.built();
  nbuilds_++;
}

// On the lattice grid, the candidates whose two sites are a site offset apart that many
// candidates share (the axis and face-diagonal neighbours) are found each step from the site
// arrays, with contiguous loads over every site pair that far apart (fastpair::grid_contact_sites);
// the others (few: pairs that came close across a crack, or at an offset with few candidates) are
// tested one by one. Sites without an atom get positions so far apart (1e300 and more) that every
// squared distance with them overflows to infinity: no pair with them is returned.
void PairPeriPMBFast::classify_contacts()
{
  cgrid_ = grid_ok_ && pericrack::fastpair::grid_kernels_available();
  cnear_.clear();
  cnear_reach_.clear();
  cfar_ii_.clear();
  cfar_k_.clear();
  if (!cgrid_) return;
  const int nall = atom->nlocal + atom->nghost;
  ii_of_.assign(nall, -1);
  for (int ii = 0; ii < list->inum; ii++) ii_of_[list->ilist[ii]] = ii;
  for (int g = 0; g < gn_; g++)
    if (atom_of_[g] < 0) gx_[g] = gy_[g] = gz_[g] = 1e300 * (1.0 + static_cast<double>(g) / gn_);
  // candidates per site offset (up to the bonds' largest) and the largest reach among them
  int omax = 0;
  for (int d = 0; d < dirs_.size(); d++) omax = std::max(omax, dirs_.offset(d));
  std::vector<int> count(omax + 1, 0);
  std::vector<float> most(omax + 1, 0.0f);
  const int *gof = g_of_.data();
  auto offset_of = [&](int i, int k) { return std::abs(gof[cj_[k] & NEIGHMASK] - gof[i]); };
  for (int ii = 0; ii < list->inum; ii++) {
    const int i = list->ilist[ii];
    for (int k = coff_[ii]; k < coff_[ii + 1]; k++) {
      const int o = offset_of(i, k);
      if (o == 0 || o > omax) continue;
      count[o]++;
      most[o] = std::max(most[o], creach_[k]);
    }
  }
  // an offset is scanned when its candidates number a sixteenth of the sites or more
  std::vector<char> scanned(omax + 1, 0);
  for (int o = 1; o <= omax; o++)
    if (16L * count[o] >= gn_) {
      scanned[o] = 1;
      cnear_.push_back(o);
      cnear_reach_.push_back(static_cast<double>(most[o]));
    }
  for (int ii = 0; ii < list->inum; ii++) {
    const int i = list->ilist[ii];
    for (int k = coff_[ii]; k < coff_[ii + 1]; k++) {
      const int o = offset_of(i, k);
      if (o == 0 || o > omax || !scanned[o]) cfar_ii_.push_back(ii), cfar_k_.push_back(k);
    }
  }
}

// the candidate entry of the pair (i, j) in i's candidates, -1 if i has none for j
int PairPeriPMBFast::find_candidate(int i, int j) const
{
  const int ii = ii_of_[i];
  if (ii < 0) return -1;
  for (int k = coff_[ii]; k < coff_[ii + 1]; k++)
    if ((cj_[k] & NEIGHMASK) == j) return k;
  return -1;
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
  double evdwl = 0.0;
  // LAMMPS' per-atom x is contiguous: one load less per pair (no list entries: x may be null)
  const double *xf = list->inum > 0 ? x[0] : nullptr;
  // candidate k of list entry ii within its reach (most pairs, not in contact, leave here
  // without a square root)
  auto in_reach = [&](int ii, int k) {
    const double *xi = xf + 3 * static_cast<size_t>(list->ilist[ii]);
    const double *xj = xf + 3 * static_cast<size_t>(cj_[k] & NEIGHMASK);
    const double delx = xi[0] - xj[0], dely = xi[1] - xj[1], delz = xi[2] - xj[2];
    return !(delx * delx + dely * dely + delz * delz >= creach_[k]);
  };

  // the candidates within their reach, in candidate order
  chits_.clear();
  if (cgrid_) {
    for (size_t q = 0; q < cnear_.size(); q++) {
      const int off = cnear_[q];
      csites_.clear();
      pericrack::fastpair::grid_contact_sites(gx_.data(), gy_.data(), gz_.data(), gn_, off, cnear_reach_[q], csites_);
      for (const int g : csites_) {
        const int lo = atom_of_[g], hi = atom_of_[g + off];
        if (lo < 0 || hi < 0) continue;
        // the pair's candidate entry, in the list of whichever end holds it
        int owner = lo, k = find_candidate(lo, hi);
        if (k < 0) k = find_candidate(owner = hi, lo);
        if (k >= 0 && in_reach(ii_of_[owner], k)) chits_.push_back(k);
      }
    }
    for (size_t q = 0; q < cfar_k_.size(); q++)
      if (in_reach(cfar_ii_[q], cfar_k_[q])) chits_.push_back(cfar_k_[q]);
    std::sort(chits_.begin(), chits_.end());
  } else {
    for (int ii = 0; ii < list->inum; ii++)
      for (int k = coff_[ii]; k < coff_[ii + 1]; k++)
        if (in_reach(ii, k)) chits_.push_back(k);
  }

  int ii = 0;
  for (const int k : chits_) {
    while (coff_[ii + 1] <= k) ii++;
    const int i = list->ilist[ii], j = cj_[k] & NEIGHMASK;
    const double delx = x[i][0] - x[j][0], dely = x[i][1] - x[j][1], delz = x[i][2] - x[j][2];
    const double rsq = delx * delx + dely * dely + delz * delz;
    double delx0 = x0[i][0] - x0[j][0], dely0 = x0[i][1] - x0[j][1], delz0 = x0[i][2] - x0[j][2];
    if (periodic) pericrack::minimum_image(domain, delx0, dely0, delz0);
    const double rsq0 = delx0 * delx0 + dely0 * dely0 + delz0 * delz0;
    const int itype = type[i], jtype = type[j];
    const double r = sqrt(rsq);
    const double d_ij = pericrack::pmb::contact_distance(rsq0, lc_);
    if (!(r < d_ij)) continue;
    ncontacts_++;
    const double dr = r - d_ij;
    const double rk = pericrack::pmb::contact_force_density(kspring[itype][jtype], vfrac[j], dr, cut[itype][jtype]);
    const double fpair = pericrack::pmb::force_factor(rk, r);
    f[i][0] += delx * fpair;
    f[i][1] += dely * fpair;
    f[i][2] += delz * fpair;
    if (newton_pair || j < nlocal) {
      f[j][0] -= delx * fpair;
      f[j][1] -= dely * fpair;
      f[j][2] -= delz * fpair;
    }
    if (eflag) evdwl = pericrack::pmb::bond_energy(rk, dr);
    if (evflag) ev_tally(i, j, nlocal, newton_pair, evdwl, 0.0, fpair * vfrac[i], delx, dely, delz);
  }
}

// zeroes j's partner entry of itag: the other half of a bond that breaks, or a partner gone
void PairPeriPMBFast::compute(int eflag, int vflag)
{
  ev_init(eflag, vflag);
  double t0 = MPI_Wtime();
  if (cache_stale()) {
    rebuild_cache();
    if (timing_)
      utils::logmesg(lmp, "peri/pmb/fast cache: built in {:.4f} s\n", MPI_Wtime() - t0);
  }
  const double t1 = MPI_Wtime();
  time_[0] += t1 - t0;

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
  const double inf = std::numeric_limits<double>::infinity();
  for (int i = 0; i < nlocal; i++) s0_new[i] = -inf;

  const bool periodic = domain->xperiodic || domain->yperiodic || domain->zperiodic;
  const bool generic = !grid_ok_ && (periodic || !uniform_ok_ || (evflag && num_tally_compute > 0));
  // The lean paths (one type) break a bond when its stretch exceeds the smaller threshold of its
  // two ends, and keep per atom the largest s00 - alpha * stretch over its bonds. Under the
  // minimum-stretch rule of newer hosts the threshold of an atom is s00 - alpha * smin (alpha >= 0,
  // init_style), and tracking with s00 = 0, alpha = 1 keeps -smin exactly (a negation).
  double *s0 = atom->s0, *smin = pericrack::atom_smin(atom);
  const bool smin_lean = pericrack::host_smin_rule && !generic;
  thr_ptr_ = s0;
  tr_s00_ = s00[1][1];
  tr_alpha_ = alpha[1][1];
  if (smin_lean) {
    const int nall = nlocal + atom->nghost;
    thr_.resize(nall);
    for (int a = 0; a < nall; a++) thr_[a] = pericrack::pmb::threshold_candidate(s00[1][1], alpha[1][1], smin[a]);
    thr_ptr_ = thr_.data();
    tr_s00_ = 0.0;
    tr_alpha_ = 1.0;
  }
  if (pericrack::host_smin_rule && generic) smin_new_.assign(nlocal, inf);

  // the contact forces first (on the grid from this step's site arrays), then the bonds'
  if (grid_ok_) grid_copy_in();
  const double tc = MPI_Wtime();
  contact_forces(eflag);
  const double tc2 = MPI_Wtime();
  time_[1] += tc2 - tc;

  if (grid_ok_) bond_forces_grid(eflag);
  else if (periodic) bond_forces<true>(eflag);
  else if (generic) bond_forces<false>(eflag);
  else if (evflag) bond_forces_uniform<true>(eflag);
  else bond_forces_uniform<false>(eflag);

  // the state the next step breaks by; an atom without intact bonds breaks none
  for (int i = 0; i < nlocal; i++) {
    const bool none = std::isinf(s0_new[i]);
    if (smin_lean) {
      smin[i] = none ? -DBL_MAX : 0.0 - s0_new[i];
      s0[i] = none ? DBL_MAX : pericrack::pmb::threshold_candidate(s00[1][1], alpha[1][1], smin[i]);
    } else {
      s0[i] = none ? DBL_MAX : s0_new[i];
      if (smin) smin[i] = std::isinf(smin_new_[i]) ? -DBL_MAX : smin_new_[i];
    }
  }
  time_[2] += MPI_Wtime() - t1 - (tc2 - tc);
}

template <bool PERIODIC> void PairPeriPMBFast::bond_forces(int eflag)
{
  // flat views of LAMMPS' contiguous per-atom arrays: one load less per access than x[j][0]
  const double *xb = atom->x[0];
  double *fb = atom->f[0];
  const double *vfrac = atom->vfrac;
  const double *s0 = atom->s0;
  const double *smin = pericrack::atom_smin(atom);    // the minimum-stretch rule (newer hosts)
  double *smin_new = smin ? smin_new_.data() : nullptr;
  const int *type = atom->type;
  const tagint *tag = atom->tag;
  const int nlocal = atom->nlocal;
  const int nt1 = atom->ntypes + 1;
  const bool one = atom->ntypes == 1;
  const pericrack::BondRows rows = bonds_.rows();
  const double half_lc = 0.5 * lc_;
  const double *tk = ktab_k_.data(), *td = ktab_d_.data();
  const double *ts00 = ktab_s00_.data(), *ta = ktab_a_.data();
  const double k1 = tk[nt1 + 1], d1 = td[nt1 + 1], s001 = ts00[nt1 + 1], a1 = ta[nt1 + 1];
  const int *bent = cache_.ent.data();

  int *kj = kj_.data(), *ks = ks_.data(), *kt = kt_.data();
  double *kdx = kdx_.data(), *kdy = kdy_.data(), *kdz = kdz_.data(), *kr0 = kr0_.data();
  double *kst = kst_.data(), *kfi = kfi_.data(), *kfj = kfj_.data(), *kdr = kdr_.data();
  double *kri = kri_.data(), *krj = krj_.data();
  double *kvj = kvj_.data(), *kK = kK_.data(), *kD = kD_.data();

  for (int i = 0; i < nlocal; i++) {
    const int e0 = cache_.off[i];
    if (e0 == cache_.off[i + 1]) continue;
    const double xi = xb[3 * i], yi = xb[3 * i + 1], zi = xb[3 * i + 2];
    const int itype = type[i];
    const tagint *prow = rows.tag_row(i);
    const double *r0row = rows.length_row(i);

    if (prefetch_ && i + PREFETCH_AHEAD < nlocal) {
      const int ia = i + PREFETCH_AHEAD;
      prefetch_rows(rows, ia, cache_.off[ia + 1] - cache_.off[ia]);
    }

    // gather the cached bonds of i still intact (its first slots, see rebuild_cache)
    int n = 0;
    const int nown = cache_.off[i + 1] - e0;
    const int *erow = bent + e0;
    for (int s = 0; s < nown; s++) {
      if (prow[s] == 0) continue;
      const int ent = erow[s];
      const int j = ent & JMASK;
      double dx = xi - xb[3 * j], dy = yi - xb[3 * j + 1], dz = zi - xb[3 * j + 2];
      if (PERIODIC) pericrack::minimum_image(domain, dx, dy, dz);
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

    const CacheBonds cb{n, kdx, kdy, kdz, kr0, kvj, kK, kD, k1, d1, vfrac[i], half_lc, kst, kdr, kri, krj, kfi, kfj};
    cache_bonds(cb, one);

    // apply, break, and update s0
    double fx = 0.0, fy = 0.0, fz = 0.0, s0i = s0_new[i];
    double smi = smin ? smin_new[i] : 0.0;
    const double s0_i = s0[i];
    for (int k = 0; k < n; k++) {
      const int j = kj[k] & JMASK;
      const bool both = kj[k] & BOTH;
      const double fbi = kfi[k];
      fx += kdx[k] * fbi;
      fy += kdy[k] * fbi;
      fz += kdz[k] * fbi;
      const double stretch = kst[k];
      const double s0n = pericrack::pmb::threshold_candidate(one ? s001 : ts00[kt[k]], one ? a1 : ta[kt[k]], stretch);
      s0i = std::max(s0i, s0n);
      if (both) {
        const double fbj = kfj[k];
        fb[3 * j] -= kdx[k] * fbj;
        fb[3 * j + 1] -= kdy[k] * fbj;
        fb[3 * j + 2] -= kdz[k] * fbj;
        s0_new[j] = std::max(s0_new[j], s0n);
        if (smin) smin_new[j] = std::min(smin_new[j], stretch);
      }
      if (smin) smi = std::min(smi, stretch);
      if (evflag) {
        // tallied as peri/pmb does for each half: newton off, I-I, factor 1/2
        const double ei = eflag ? pericrack::pmb::bond_energy(kri[k], kdr[k]) : 0.0;
        ev_tally(i, i, nlocal, 0, 0.5 * ei, 0.0, 0.5 * fbi * vfrac[i], kdx[k], kdy[k], kdz[k]);
        if (both) {
          const double ej = eflag ? pericrack::pmb::bond_energy(krj[k], kdr[k]) : 0.0;
          ev_tally(j, j, nlocal, 0, 0.5 * ej, 0.0, 0.5 * kfj[k] * vfrac[j], kdx[k], kdy[k], kdz[k]);
        }
      }
      // the state of the previous step at both ends, by the host's rule
      const bool brk = smin ? pericrack::pmb::breaks_smin(stretch, one ? s001 : ts00[kt[k]], one ? a1 : ta[kt[k]],
                                                          smin[i], smin[j])
                            : pericrack::pmb::breaks_min_s0(stretch, s0_i, s0[j]);
      if (brk) {
        rows.break_entry(i, ks[k]);
        if (both) rows.break_reverse(j, tag[i]);
      }
    }
    fb[3 * i] += fx;
    fb[3 * i + 1] += fy;
    fb[3 * i + 2] += fz;
    s0_new[i] = s0i;
    if (smin) smin_new[i] = smi;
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
  const double *s0 = thr_ptr_;    // the breaking thresholds (see compute)
  const tagint *tag = atom->tag;
  const pericrack::BondRows rows = bonds_.rows();
  const double kv = kspring[1][1] * atom->vfrac[0];    // = kspring * vfrac[j] for every j
  const double delta = ktab_d_[nt1 + 1], s001 = tr_s00_, a1 = tr_alpha_;
  const double half_lc = 0.5 * lc_;
  const bool alpha0 = a1 == 0.0;
  const int *bent = cache_.ent.data();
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
    const int e0 = cache_.off[i], n = cache_.off[i + 1] - e0;
    if (n == 0) continue;
    if (prefetch_ && i + PREFETCH_AHEAD < nlocal) {
      const int ia = i + PREFETCH_AHEAD;
      prefetch_rows(rows, ia, cache_.off[ia + 1] - cache_.off[ia]);
    }
    const double xi = xb[3 * i], yi = xb[3 * i + 1], zi = xb[3 * i + 2];
    const int *erow = bent + e0;
    const tagint *prow = rows.tag_row(i);
    for (int k = 0; k < n; k++) {
      const int j = erow[k] & JMASK;
      kdx[k] = xi - xb[3 * j];
      kdy[k] = yi - xb[3 * j + 1];
      kdz[k] = zi - xb[3 * j + 2];
    }
    cache_bonds_uniform(n, kdx, kdy, kdz, rows.length_row(i), kv, delta, half_lc, kfb, kst, krk, kdr);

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
      const double cand = alpha0 ? s001 : pericrack::pmb::threshold_candidate(s001, a1, stretch);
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
        const double evdwl = eflag ? pericrack::pmb::bond_energy(krk[k], kdr[k]) : 0.0;
        tally_half(i, 0.5 * evdwl, 0.5 * f1 * vf, kdx[k], kdy[k], kdz[k]);
        if (ent & BOTH) tally_half(j, 0.5 * evdwl, 0.5 * f1 * vf, kdx[k], kdy[k], kdz[k]);
      }
      if (pericrack::pmb::breaks_min_s0(stretch, s0_i, s0[j])) {
        rows.break_entry(i, k);
        if (ent & BOTH) rows.break_reverse(j, tag[i]);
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

// ---- lattice path ------------------------------------------------------------------------------

void PairPeriPMBFast::release_grid()
{
  grid_ok_ = false;
  gn_ = 0;
  gR_ = -1;
  dirs_.release();
  for (auto *v : {&g_of_, &atom_of_, &glat_}) std::vector<int>().swap(*v);
  std::vector<tagint>().swap(gtag_);
  std::vector<uint8_t>().swap(gslot_);
  for (auto *v : {&gx_, &gy_, &gz_, &gs0_, &gfx_, &gfy_, &gfz_, &gsm_}) site_vector<double>().swap(*v);
  for (auto *v : {&gthr_hi_, &gthr_lo_, &gsmin_}) site_vector<float>().swap(*v);
}

// The bonds of local atom i into the slots (fill) or only their directions (!fill). Returns -1
// if one cannot be represented, else the number of directions that were new (with fill, no slot
// is written once one is new: the caller then starts again with the larger set).
int PairPeriPMBFast::grid_scan_atom(int i, bool fill)
{
  const pericrack::BondRows rows = bonds_.rows();
  const int *li = &glat_[3 * i];
  int added = 0;
  for (int s = 0; s < rows.size(i); s++) {
    if (!rows.intact(i, s)) continue;
    const int j = atom->map(rows.tag(i, s));
    if (j < 0) {
      rows.break_entry(i, s);    // as peri/pmb: a partner this rank cannot see is dropped
      continue;
    }
    bool lower, fresh;
    const int d = dirs_.find(li, &glat_[3 * j], lower, fresh);
    if (d < 0) return -1;
    added += fresh;
    if (!fill || added) continue;
    // the class of r0 in direction d: its exact bit pattern
    const int c = dirs_.r0_class(d, rows.length(i, s), grid_maxcls_);
    if (c < 0) return -1;
    uint8_t &slot = gslot_[static_cast<size_t>(d) * gn_ + (lower ? g_of_[i] : g_of_[j])];
    if ((slot & (G_LO | G_HI)) && (slot & G_CLS) != c) return -1;
    const uint8_t bit = lower ? G_LO : G_HI;
    if (!(slot & bit)) ghalves_++;
    slot |= static_cast<uint8_t>(bit | c);
  }
  return added;
}

// Lattice coordinates and sites of all local and ghost atoms into glat_, g_of_, atom_of_ and
// gtag_ (grid shape as set); false if an atom is off the lattice or the grid, or two share a site.
bool PairPeriPMBFast::grid_place_atoms()
{
  const int nall = atom->nlocal + atom->nghost;
  double **x0 = atom->x0;
  glat_.resize(3 * static_cast<size_t>(nall));
  g_of_.resize(nall);
  atom_of_.assign(gn_, -1);
  gtag_.resize(gn_);
  for (int a = 0; a < nall; a++) {
    int *l = &glat_[3 * a];
    if (!lattice_coords(x0[a], gxref_, lc_, l)) return false;
    long g = 0;
    for (int c = 0; c < 3; c++) {
      const int k = l[c] - glo_[c];
      if (k < 0 || k >= gext_[c]) return false;
      g += k * gstride_[c];
    }
    if (atom_of_[g] >= 0) return false;
    atom_of_[g] = a;
    g_of_[a] = static_cast<int>(g);
    gtag_[g] = atom->tag[a];
  }
  return true;
}

// Builds the grid cache from the partner rows; false (grid released) when the atoms are not on
// the sites of one simple cubic lattice, the box grid would be much larger than the atom count,
// a direction has more than G_NCLS distinct r0, or the two halves of a bond disagree on r0.
// Along an axis where this rank does not hold the whole system the grid reaches GRID_MARGIN
// sites further, so that it survives atoms migrating between ranks (grid_update).
bool PairPeriPMBFast::build_grid()
{
  grid_ok_ = false;
  const int nlocal = atom->nlocal, nall = nlocal + atom->nghost;
  if (nlocal == 0 || !bonds_.built()) return release_grid(), false;
  double **x0 = atom->x0;
  int lo[3] = {INT_MAX, INT_MAX, INT_MAX}, hi[3] = {INT_MIN, INT_MIN, INT_MIN};
  for (int a = 0; a < nall; a++) {
    int l[3];
    if (!lattice_coords(x0[a], gxref_, lc_, l)) return release_grid(), false;
    for (int c = 0; c < 3; c++) {
      lo[c] = std::min(lo[c], l[c]);
      hi[c] = std::max(hi[c], l[c]);
    }
  }
  const GridShape shape = grid_shape(lo, hi, gtop_, GRID_MARGIN);
  if (shape.sites > 4.0 * nall + 4096.0 || shape.sites > 1e9) return release_grid(), false;
  const int gn = static_cast<int>(shape.sites);
  const int R = static_cast<int>(cut[1][1] / lc_) + 1;
  // directions are oriented by their site offset: a new shape of the grid starts them afresh
  if (gn != gn_ || R != gR_ || !std::equal(shape.stride, shape.stride + 3, gstride_)) {
    dirs_.reset(R, shape.stride, lc_);
    gn_ = gn;
    gR_ = R;
    std::copy(shape.stride, shape.stride + 3, gstride_);
  }
  std::copy(shape.lo, shape.lo + 3, glo_);
  std::copy(shape.ext, shape.ext + 3, gext_);
  if (!grid_place_atoms()) return release_grid(), false;

  if (dirs_.size() == 0) {
    for (int i = 0; i < nlocal; i++)
      if (grid_scan_atom(i, false) < 0) return release_grid(), false;
  }
  if (dirs_.size() == 0) return release_grid(), false;    // no bonds
  for (int tries = 0;; tries++) {
    gslot_.assign(static_cast<size_t>(dirs_.size()) * gn + G_PAD, 0);
    ghalves_ = 0;
    int added = 0;
    // in site order, so that the slots written move along each direction's row
    for (int g = 0; g < gn && added == 0; g++) {
      const int i = atom_of_[g];
      if (i >= 0 && i < nlocal) added = grid_scan_atom(i, true);
    }
    if (added < 0 || tries > 1) return release_grid(), false;
    if (added == 0) break;
  }
  const double kv = kspring[1][1] * atom->vfrac[0];    // = kspring * vfrac[j] for every j
  for (int d = 0; d < dirs_.size(); d++) {
    double *t = dirs_.table(d);
    for (int c = 0; c < dirs_.classes()[d]; c++)
      t[G_NCLS + c] = kv * pericrack::pmb::horizon_scale(t[c], cut[1][1], 0.5 * lc_);
  }
  for (auto *v : {&gx_, &gy_, &gz_, &gs0_, &gfx_, &gfy_, &gfz_}) v->assign(gn + G_PAD, 0.0);
  gsm_.assign(gn + G_PAD, -std::numeric_limits<double>::infinity());
  for (auto *v : {&gthr_hi_, &gthr_lo_}) v->assign(gn + G_PAD, 0.0f);
  gsmin_.assign(gn + G_PAD, std::numeric_limits<float>::infinity());
  grid_ok_ = true;
  g_nlocal_ = nlocal;
  if (timing_)
    utils::logmesg(lmp, "peri/pmb/fast cache: lattice grid of {} sites, {} directions, at most {} r0 per direction\n",
                   gn, dirs_.size(), dirs_.most_classes());
  return true;
}

// On a re-neighbouring, updates the grid in place: atoms keep their sites (a site is a reference
// position), so only the ends that stopped or started being local here, and partners that this
// rank no longer sees, change slots. False (the caller builds afresh) if an atom falls outside the
// grid, a bond needs a new direction or class, or a partner entry was zeroed by other code since
// the last build or update (bonds only break: the count of intact halves would differ).
bool PairPeriPMBFast::grid_update()
{
  const int nlocal = atom->nlocal;
  if (!grid_ok_ || !bonds_.built() || nlocal == 0) return false;
  std::vector<int> prev;
  prev.swap(atom_of_);
  const std::vector<tagint> prev_tag(gtag_);
  if (!grid_place_atoms()) return false;
  const int old_nlocal = g_nlocal_, ndir = dirs_.size();
  auto was_local = [&](int g) { return prev[g] >= 0 && prev[g] < old_nlocal; };
  auto is_local = [&](int g) { return atom_of_[g] >= 0 && atom_of_[g] < nlocal; };
  auto clear = [&](size_t k, uint8_t bit) {
    if (gslot_[k] & bit) ghalves_--;
    gslot_[k] &= static_cast<uint8_t>(~bit);
  };
  for (int g = 0; g < gn_; g++) {
    const bool left = was_local(g) && !is_local(g), gone = prev[g] >= 0 && atom_of_[g] < 0;
    if (!left && !gone) continue;
    for (int d = 0; d < ndir; d++) {
      const int off = dirs_.offset(d);
      const size_t up = static_cast<size_t>(d) * gn_ + g, down = up - off;    // g lower / upper end
      if (left) {
        clear(up, G_LO);
        if (g >= off) clear(down, G_HI);
      }
      if (!gone) continue;
      // a partner this rank no longer sees: dropped at its local ends, as peri/pmb does
      if (g + off < gn_ && (gslot_[up] & G_HI)) {
        if (is_local(g + off)) bonds_.rows().break_reverse(atom_of_[g + off], prev_tag[g]);
        clear(up, G_HI);
      }
      if (g >= off && (gslot_[down] & G_LO)) {
        if (is_local(g - off)) bonds_.rows().break_reverse(atom_of_[g - off], prev_tag[g]);
        clear(down, G_LO);
      }
    }
  }
  for (int g = 0; g < gn_; g++)
    if (is_local(g) && !was_local(g) && grid_scan_atom(atom_of_[g], true) != 0) return false;
  long intact = 0;
  for (int i = 0; i < nlocal; i++) intact += bonds_.intact_count(i);
  if (intact != ghalves_) return false;
  g_nlocal_ = nlocal;
  return true;
}

// This step's positions and thresholds into the site arrays (in site order: the site arrays are
// written in sequence and the atoms' rows read; the atoms' order is LAMMPS', by spatial bins, not
// the grid's), and whether every threshold is the same (the breaking rule of alpha = 0), so that
// the double kernel need not load them.
void PairPeriPMBFast::grid_copy_in()
{
  double **x = atom->x;
  const double *s0 = thr_ptr_;    // the breaking thresholds (see compute)
  const int *aog = atom_of_.data();
  const bool mixed = mixed_step();
  double *gx = gx_.data(), *gy = gy_.data(), *gz = gz_.data(), *gs0 = gs0_.data();
  float *th = gthr_hi_.data(), *tl = gthr_lo_.data();
  bool uniform = true;
  const double s0_first = atom->nlocal + atom->nghost > 0 ? s0[0] : 0.0;
  for (int g = 0; g < gn_; g++) {
    const int a = aog[g];
    if (a < 0) continue;
    gx[g] = x[a][0];
    gy[g] = x[a][1];
    gz[g] = x[a][2];
    if (mixed) split_threshold(s0[a], th[g], tl[g]);
    else gs0[g] = s0[a];
    uniform &= s0[a] == s0_first;
  }
  g_uniform_ = uniform;
  g_s0_first_ = s0_first;
}

void PairPeriPMBFast::bond_forces_grid(int eflag)
{
  const int nlocal = atom->nlocal;
  double **f = atom->f;
  const int *aog = atom_of_.data();
  // per-atom tallies or tally computes: the force pass without, then a scalar tally pass
  const bool scalar_ev = evflag && (eflag_atom || vflag_atom || num_tally_compute > 0);
  const bool mixed = mixed_step();
  double *gx = gx_.data(), *gy = gy_.data(), *gz = gz_.data(), *gs0 = gs0_.data();
  float *th = gthr_hi_.data(), *tl = gthr_lo_.data();
  const bool uniform = g_uniform_;
  // the force and statistic arrays hold 0 and -inf (+inf) at every site here: set so by the grid
  // build, written by the kernels at local sites only, and reset there by the copy-out below

  GridArgs a;
  a.gn = gn_;
  a.ndir = dirs_.size();
  a.goff = dirs_.offsets();
  a.ncls = dirs_.classes();
  a.slot = gslot_.data();
  a.tab = dirs_.tables();
  a.x = gx;
  a.y = gy;
  a.z = gz;
  a.s0 = gs0;
  a.s0_uniform = uniform;
  a.s0_value = g_s0_first_;
  a.fx = gfx_.data();
  a.fy = gfy_.data();
  a.fz = gfz_.data();
  a.smax = gsm_.data();
  a.smin = gsmin_.data();
  a.xi_d = dirs_.xi();
  a.thr_hi = th;
  a.thr_lo = tl;
  a.s00 = tr_s00_;
  a.alpha = tr_alpha_;
  a.vf = atom->vfrac[0];
  a.eng = evflag && !scalar_ev && eflag_global && eflag;
  a.vir = evflag && !scalar_ev && vflag_global;
  a.block = block_;
  a.gather = grid_gather_;
  gbreaks_.clear();
  const double tk = MPI_Wtime();
  if (mixed) grid_forces_mixed(a, gbreaks_);
  else grid_forces_double(a, gbreaks_);
  time_[3] += MPI_Wtime() - tk;
  nsteps_[mixed ? 1 : 0]++;
  if (!mixed && uniform) nsteps_[2]++;
  if (scalar_ev) grid_tally_scalar(eflag);
  eng_vdwl += a.esum;
  for (int c = 0; c < 6; c++) virial[c] += a.vsum[c];

  // the threshold statistic: the largest s00 - alpha * stretch over the intact bonds, which for
  // alpha >= 0 (init_style) is s00 - alpha * (the smallest stretch)
  const double inf = std::numeric_limits<double>::infinity();
  for (int g = 0; g < gn_; g++) {
    const int i = aog[g];
    if (i < 0 || i >= nlocal) continue;
    f[i][0] += gfx_[g];
    f[i][1] += gfy_[g];
    f[i][2] += gfz_[g];
    gfx_[g] = gfy_[g] = gfz_[g] = 0.0;
    if (!mixed) {
      s0_new[i] = gsm_[g];
      gsm_[g] = -inf;
    } else {
      if (std::isinf(gsmin_[g]) && gsmin_[g] > 0) s0_new[i] = -inf;
      else s0_new[i] = tr_alpha_ == 0.0 ? tr_s00_ : pericrack::pmb::threshold_candidate(tr_s00_, tr_alpha_, static_cast<double>(gsmin_[g]));
      gsmin_[g] = std::numeric_limits<float>::infinity();
    }
  }

  // bonds that broke: both local halves in the partner rows, and the slot
  const tagint *tag = atom->tag;
  const pericrack::BondRows rows = bonds_.rows();
  for (long b : gbreaks_) {
    const int d = static_cast<int>(b / gn_), g = static_cast<int>(b % gn_);
    uint8_t &slot = gslot_[b];
    const int ilo = atom_of_[g], ihi = atom_of_[g + dirs_.offset(d)];
    // both local halves in the partner rows (damage/atom, precut and crack/tip read them)
    if (slot & G_LO) rows.break_reverse(ilo, tag[ihi]), ghalves_--;
    if (slot & G_HI) rows.break_reverse(ihi, tag[ilo]), ghalves_--;
    slot = 0;
  }
}

// energy and virial through ev_tally for each local half (per-atom tallies, tally computes):
// the bond arithmetic of the kernel, scalar (pmb/pmb.h)
void PairPeriPMBFast::grid_tally_scalar(int eflag)
{
  const int nlocal = atom->nlocal;
  const double vf = atom->vfrac[0];
  for (int d = 0; d < dirs_.size(); d++) {
    const int off = dirs_.offset(d);
    const double *t = dirs_.tables() + 2 * G_NCLS * d;
    const uint8_t *sl = &gslot_[d * gn_];
    for (int g = 0; g + off < gn_; g++) {
      if (!(sl[g] & (G_LO | G_HI))) continue;
      const double dx = gx_[g] - gx_[g + off], dy = gy_[g] - gy_[g + off], dz = gz_[g] - gz_[g + off];
      const pericrack::pmb::Bond b = pericrack::pmb::bond(dx * dx + dy * dy + dz * dz, t[sl[g] & G_CLS], t[G_NCLS + (sl[g] & G_CLS)]);
      const double ehalf = eflag ? pericrack::pmb::half_bond_energy(b.rk, b.dr) : 0.0;
      if (sl[g] & G_LO) {
        const int i = atom_of_[g];
        ev_tally(i, i, nlocal, 0, ehalf, 0.0, 0.5 * b.fbond * vf, dx, dy, dz);
      }
      if (sl[g] & G_HI) {
        const int i = atom_of_[g + off];
        ev_tally(i, i, nlocal, 0, ehalf, 0.0, 0.5 * b.fbond * vf, -dx, -dy, -dz);
      }
    }
  }
}

double PairPeriPMBFast::memory_usage()
{
  double bytes = PairPeriPMB::memory_usage();
  bytes += (double) cache_.off.capacity() * sizeof(int) + (double) cache_.ent.capacity() * sizeof(int);
  bytes += (double) (coff_.capacity() + cj_.capacity()) * sizeof(int) + (double) creach_.capacity() * sizeof(float);
  bytes += (double) kj_.capacity() * (3 * sizeof(int) + 13 * sizeof(double));
  bytes += (double) (g_of_.capacity() + atom_of_.capacity() + glat_.capacity()) * sizeof(int) +
      (double) gtag_.capacity() * sizeof(tagint) + (double) dirs_.bytes();
  bytes += (double) gslot_.capacity() + (double) gbreaks_.capacity() * sizeof(long);
  for (auto *v : {&gx_, &gy_, &gz_, &gs0_, &gfx_, &gfy_, &gfz_, &gsm_}) bytes += (double) v->capacity() * sizeof(double);
  for (auto *v : {&gthr_hi_, &gthr_lo_, &gsmin_}) bytes += (double) v->capacity() * sizeof(float);
  return bytes;
}
