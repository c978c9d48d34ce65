#include "pair_peri_pmb_fast.h"

#include "fastpair/grid_kernel.h"
#include "host/style_args.h"
#include "pmb/pmb.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "force.h"
#include "lattice.h"
#include "memory.h"
#include "neigh_list.h"
#include "neighbor.h"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;
using namespace pericrack::fastpair;

PairPeriPMBFast::PairPeriPMBFast(LAMMPS *lmp) : PairPeriPMB(lmp) {}

// pair_style peri/pmb/fast [path auto|grid|cache|generic] [precision double|mixed|single]
//                          [timing yes|no] [prefetch yes|no] [lookup permute|gather]
//                          [classes N] [block N]
void PairPeriPMBFast::settings(int narg, char **arg)
{
  pericrack::Args args(lmp, narg, arg, "Pair style peri/pmb/fast");
  path_ = PATH_AUTO;
  precision_ = GridKernel::Double;
  timing_ = false;
  prefetch_ = true;
  grid_set_.gather = false;
  grid_set_.max_classes = G_NCLS;
  grid_set_.block = 4096;
  for (int iarg = 0; iarg < narg; iarg += 2) {
    const std::string key = arg[iarg];
    args.once(key);
    auto choice = [&](std::initializer_list<const char *> words) {
      args.need(iarg, 1);
      return args.one_of(iarg + 1, key, words);
    };
    if (key == "path") path_ = choice({"auto", "grid", "cache", "generic"});
    else if (key == "precision") precision_ = static_cast<GridKernel>(choice({"double", "mixed", "single"}));
    else if (key == "timing") timing_ = choice({"no", "yes"}) == 1;
    else if (key == "prefetch") prefetch_ = choice({"no", "yes"}) == 1;
    else if (key == "lookup") grid_set_.gather = choice({"permute", "gather"}) == 1;
    else if (key == "classes") {
      args.need(iarg, 1);
      grid_set_.max_classes = args.integer(iarg + 1, key, 0);
      if (grid_set_.max_classes > G_NCLS) args.fail(key, fmt::format("must be 0 to {}, not {}", G_NCLS, arg[iarg + 1]));
    } else if (key == "block") {
      args.need(iarg, 1);
      grid_set_.block = args.integer(iarg + 1, key, 16);
      if (grid_set_.block % 16) args.fail(key, fmt::format("must be a positive multiple of 16, not {}", arg[iarg + 1]));
    } else
      error->all(FLERR, "Pair style peri/pmb/fast: unknown keyword {} (path, precision, timing, prefetch, "
                 "lookup, classes, block)", key);
  }
  if (precision_ != GridKernel::Double && (path_ == PATH_CACHE || path_ == PATH_GENERIC))
    error->all(FLERR, "Pair style peri/pmb/fast: precision {} needs the lattice-grid path (path auto or grid)",
               precision_name());
  have_cache_ = false;
}

// peri/pmb's coefficients, then this style's keywords, so that a restart continues on the same
// path and precision
void PairPeriPMBFast::write_restart(FILE *fp)
{
  PairPeriPMB::write_restart(fp);
  const int v[7] = {0x70706d66, path_, static_cast<int>(precision_), timing_, prefetch_, grid_set_.gather | (grid_set_.max_classes << 1), grid_set_.block};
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
  if (v[2] < 0 || v[2] > 2) error->all(FLERR, "Pair style peri/pmb/fast: the restart file holds precision {}, not 0-2", v[2]);
  precision_ = static_cast<GridKernel>(v[2]);
  timing_ = v[3] != 0;
  prefetch_ = v[4] != 0;
  grid_set_.gather = (v[5] & 1) != 0;
  grid_set_.max_classes = v[5] >> 1;
  grid_set_.block = v[6];
}

const char *PairPeriPMBFast::precision_name() const
{
  return precision_ == GridKernel::Single ? "single" : precision_ == GridKernel::Mixed ? "mixed" : "double";
}

// the path and precision this run takes, in the log at init (before the run's thermo output)
void PairPeriPMBFast::log_path()
{
  const bool periodic = domain->xperiodic || domain->yperiodic || domain->zperiodic;
  std::string what;
  if (grid_allowed_)
    what = fmt::format("lattice grid{}, precision {}{}", path_ == PATH_AUTO ? " (bond cache on a rank where it does not fit)" : "",
                       precision_name(), precision_ == GridKernel::Mixed ? " (double on steps that sum energy or virial)"
                       : precision_ == GridKernel::Single ? " (energy and virial in single precision)" : "");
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
  if (narg == 6)
    pericrack::check_coefficients(lmp, arg, {"micromodulus c", "horizon delta", "critical stretch s00", "alpha"}, 3,
                                  "Pair style peri/pmb/fast");
  PairPeriPMB::coeff(narg, arg);
}

void PairPeriPMBFast::init_style()
{
  if (!atom->peri_flag) error->all(FLERR, "Pair style peri/pmb/fast requires atom style peri");
  if (atom->map_style == Atom::MAP_NONE)
    error->all(FLERR, "Pair style peri/pmb/fast requires an atom map, see atom_modify");
  pericrack::lattice_spacing(lmp, "Pair style peri/pmb/fast");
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
  const pericrack::VolumeRange vol = pericrack::volume_range(lmp);
  const double vlo = vol.lo, vhi = vol.hi;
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
  // the lattice path's common reference over all ranks; the paths' bonds and coefficients
  const pericrack::fastpair::AtomView atoms = pericrack::fastpair::atom_view(atom);
  // the grid is laid out afresh at each run's first step (its settings may have changed)
  grid_set_.single = precision_ == GridKernel::Single;
  grid_.configure(bonds_, coeffs(), lc_, grid_set_);
  grid_.set_reference(atoms, world);
  grid_.release();
  cache_.configure(bonds_, coeffs(), lc_, prefetch_);
  contact_coeffs_.fill(atom->ntypes, setflag, cut, [&](int, int, int a, int b) {
    return pericrack::pmb::contact_stiffness(kspring[a][b]);
  });
  // 'lookup gather' looks r0 classes up by gathers (as with more than 32 per direction);
  // 'classes N' gives up the grid beyond N per direction (tests of the fallback)
  const bool periodic = domain->xperiodic || domain->yperiodic || domain->zperiodic;
  grid_allowed_ = uniform_ok_ && !periodic && (path_ == PATH_AUTO || path_ == PATH_GRID) &&
      grid_kernels_available() && grid_set_.max_classes > 0;
  if (path_ == PATH_GRID && !grid_allowed_)
    error->all(FLERR, "Pair style peri/pmb/fast: path grid needs {}",
               !grid_kernels_available() ? "a CPU with AVX-512 (F and VL)"
               : grid_set_.max_classes == 0 ? "classes above 0"
               : periodic ? "a box without periodic directions"
               : "one atom type, one particle volume and a bond-breaking rule with alpha >= 0");
  if (precision_ != GridKernel::Double && !grid_allowed_ && comm->me == 0)
    error->warning(FLERR, "Pair style peri/pmb/fast: precision {} needs the lattice-grid path, which "
                   "this run cannot take ({}): the bonds are evaluated in double precision", precision_name(),
                   !grid_kernels_available() ? "no AVX-512" : periodic ? "periodic box" : "several types or volumes");
  // the mixed and single kernels track the smallest stretch per atom: max(s00 - alpha s) = s00 - alpha min(s)
  for (int i = 1; i <= atom->ntypes; i++)
    for (int j = i; j <= atom->ntypes; j++)
      if (precision_ != GridKernel::Double && setflag[i][j] && !(alpha[i][j] >= 0.0))
        error->all(FLERR, "Pair style peri/pmb/fast: precision {} needs alpha >= 0, not {}", precision_name(),
                   alpha[i][j]);
  log_path();
}

PairPeriPMBFast::~PairPeriPMBFast()
{
  const GridPath::Stats &g = grid_.stats();
  if (timing_ && comm->me == 0)
    utils::logmesg(lmp, "peri/pmb/fast times: cache {:.4f} s ({} builds), contact {:.4f} s ({} contact forces), "
                   "bonds {:.4f} s (of which the lattice-grid kernels {:.4f} s); lattice-grid steps: {} double, {} "
                   "mixed, {} single; {} of the double ones with one threshold for all\n",
                   time_[0], nbuilds_, time_[1], contacts_.contacts(), time_[2], g.kernel_s, g.double_steps,
                   g.mixed_steps, g.single_steps, g.one_threshold_steps);
}

bool PairPeriPMBFast::cache_stale() const
{
  return !have_cache_ || neighbor->ago == 0 || atom->nlocal != c_nlocal_ ||
      atom->nghost != c_nghost_ || !bonds_.rows().same_storage(c_rows_) || bonds_.built() != c_built_;
}

// At a re-neighbouring: the lattice grid updated in place or built afresh where it fits, else the
// bond cache; then the contact candidates.
void PairPeriPMBFast::rebuild()
{
  const AtomView atoms = atom_view(atom);
  bool laid_out = false;
  if (grid_allowed_ && grid_.update(atoms)) {
    if (timing_) utils::logmesg(lmp, "peri/pmb/fast cache: lattice grid updated\n");
    laid_out = true;
  } else if (grid_allowed_ && grid_.build(atoms)) {
    if (timing_)
      utils::logmesg(lmp, "peri/pmb/fast cache: lattice grid of {} sites, {} directions, at most {} r0 per "
                     "direction in a block of sites\n", grid_.sites(), grid_.directions(), grid_.most_classes());
    cache_.release_for(atoms.nlocal);    // the bond cache of the other paths is not needed
    laid_out = true;
  }
  if (!laid_out) {
    if (grid_allowed_ && path_ == PATH_AUTO && bonds_.built() && atoms.nlocal > 0 && !warned_fallback_) {
      warned_fallback_ = true;
      error->warning(FLERR, "Pair style peri/pmb/fast: the lattice grid does not fit the atoms of rank {} "
                     "(not on the sites of one simple cubic lattice, or more than {} bond lengths in a "
                     "direction within a block of sites): its bonds take the bond cache", comm->me, grid_set_.max_classes);
    }
    // (before the bond family exists, at the setup of the first run, there are no bonds to lay out)
    if (path_ == PATH_GRID && bonds_.built() && atoms.nlocal > 0)
      error->one(FLERR, "Pair style peri/pmb/fast: path grid: the atoms of this rank are not on the sites of one "
                 "simple cubic lattice, or a direction has more than {} bond lengths within a block of sites "
                 "(path auto falls back to the bond cache)", grid_set_.max_classes);
    cache_.build(atoms);
    if (timing_)
      utils::logmesg(lmp, "peri/pmb/fast cache: {} rows reordered, {} asymmetric builds\n", cache_.reordered(),
                     cache_.asymmetric_builds());
  }

  // the contact candidates; out of the full-horizon list only the pairs within contact range plus skin
  const bool copy = !short_list_ || trim_contacts_;
  contacts_.rebuild(atoms, list, domain, lc_, neighbor->skin, copy, &grid_);
  if (copy && timing_)
    utils::logmesg(lmp, "peri/pmb/fast contacts: {} candidate pairs copied from the full list\n",
                   contacts_.candidates());
  cache_.reserve_scratch(bonds_.max_row());

  have_cache_ = true;
  c_nlocal_ = atoms.nlocal;
  c_nghost_ = atoms.nghost;
  c_rows_ = bonds_.rows();
  c_built_ = bonds_.built();
  nbuilds_++;
}

void PairPeriPMBFast::compute(int eflag, int vflag)
{
  ev_init(eflag, vflag);
  double t0 = MPI_Wtime();
  if (cache_stale()) {
    rebuild();
    if (timing_) utils::logmesg(lmp, "peri/pmb/fast cache: built in {:.4f} s\n", MPI_Wtime() - t0);
  }
  const double t1 = MPI_Wtime();
  time_[0] += t1 - t0;

  if (atom->nmax > nmax) {
    memory->destroy(s0_new);
    nmax = atom->nmax;
    memory->create(s0_new, nmax, "pair:s0_new");
  }

  // the path of this step: the grid where it holds the bonds; else the bond cache, its general
  // loop for periodic images, several types or volumes, and tally computes
  const AtomView atoms = atom_view(atom);
  Step step;
  step.pair = this;
  step.domain = domain;
  step.eflag = eflag;
  step.newton_pair = force->newton_pair;
  step.tally_computes = num_tally_compute > 0;
  step.periodic = domain->xperiodic || domain->yperiodic || domain->zperiodic;
  // the copy-in and the kernel must agree: under precision mixed a step that sums energy or
  // virial takes the double kernel, whose energy is peri/pmb's; the single kernel sums them itself
  step.kernel = evflag && precision_ == GridKernel::Mixed ? GridKernel::Double : precision_;
  step.generic = !grid_.ok() && (step.periodic || !uniform_ok_ || (evflag && step.tally_computes));
  BondPath &path = grid_.ok() ? static_cast<BondPath &>(grid_) : cache_;

  thr_.begin(atoms, s0_new, step.generic, s00[1][1], alpha[1][1]);
  // the contact forces first (on the grid from this step's site arrays), then the bonds'
  if (grid_.ok()) grid_.copy_in(atoms, thr_, step.kernel);
  const double tc = MPI_Wtime();
  contacts_.forces(atoms, list, contact_coeffs_, lc_, step, &grid_);
  const double tc2 = MPI_Wtime();
  time_[1] += tc2 - tc;
  path.forces(atoms, thr_, step);
  thr_.finish(atoms);
  time_[2] += MPI_Wtime() - t1 - (tc2 - tc);
}

double PairPeriPMBFast::memory_usage()
{
  return PairPeriPMB::memory_usage() + cache_.memory_bytes() + contacts_.memory_bytes() + grid_.memory_bytes();
}
