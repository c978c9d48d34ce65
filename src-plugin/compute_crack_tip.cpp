/* compute crack/tip: the cracked particles (damage above a threshold) connected to a seed point,
   their farthest member (the tip), the crack length, path and speed.

   Connectivity across MPI ranks: every rank sends the reference positions x0 (and IDs) of its few
   cracked local particles to all ranks (MPI_Allgatherv); every rank sorts them by position and runs
   the same cell-grid flood fill (geometry/crack_cluster), so the answer is bitwise identical on any
   number of ranks. Per-atom work is one pass over the local atoms. */
#include "compute_crack_tip.h"

#include "fix_peri_precut.h"
#include "geometry/crack_cluster.h"
#include "geometry/crack_path.h"
#include "pmb/pmb.h"
#include "host/fixes.h"
#include "host/style_args.h"
#include "host/style_units.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "force.h"
#include "group.h"
#include "memory.h"
#include "modify.h"
#include "pair.h"
#include "region.h"
#include "update.h"
#include "utils.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>
#include <vector>

using namespace LAMMPS_NS;
using pericrack::Vec3;

ComputeCrackTip::ComputeCrackTip(LAMMPS *lmp, int narg, char **arg) : Compute(lmp, narg, arg)
{
  if (!atom->peri_flag || !atom->vfrac_flag)
    error->all(FLERR, "Compute crack/tip requires atom_style peri");
  if (narg < 4 || strcmp(arg[3], "seed") != 0)
    error->all(FLERR, "Compute crack/tip: missing seed x y z (the first keyword must be seed)");
  if (narg < 7) error->all(FLERR, "Compute crack/tip: keyword seed needs 3 values (x y z)");

  vector_flag = 1;
  size_vector = NVALUES;
  extvector = 0;
  vector = new double[NVALUES];
  peratom_flag = 1;    // 1 for the particles of the tracked crack, 0 else (colour it in OVITO)
  size_peratom_cols = 0;
  local_flag = 1;    // the main branch as a polyline: x y z arc, one row per point (dump local)
  size_local_cols = 4;
  size_local_rows = 0;

  pericrack::Args args(lmp, narg, arg, "Compute crack/tip");
  // precut fixes of a restart file not defined again so far (LAMMPS drops the list at init)
  restart_precut_ = pericrack::unclaimed_restart_fixes(lmp, "peri/precut");
  double scale[3];
  pericrack::units_scale(lmp, narg, arg, 7, "Compute crack/tip", scale,
                         {"seed", "notch", "link", "capture", "initiation", "edge", "resample", "branch"});
  const double sx = scale[0], sy = scale[1], sz = scale[2];
  const double slen = sx;    // scalar lengths in lattice units use the x spacing

  seed_ = Vec3(sx * args.number(4, "seed"), sy * args.number(5, "seed"),
               sz * args.number(6, "seed"));

  args.once("seed");
  seeds_ = pericrack::SeedLine(seed_);
  int iarg = 7;
  while (iarg < narg) {
    const std::string key = arg[iarg];
    args.once(key);
    if (key == "threshold") {
      args.need(iarg, 1);
      threshold_ = args.number(iarg + 1, "threshold");
      if (threshold_ < 0.0 || threshold_ >= 1.0)
        error->all(FLERR, "Compute crack/tip threshold must be in [0,1), not {}", threshold_);
      iarg += 2;
    } else if (key == "damage") {
      args.need(iarg, 1);
      if (strcmp(arg[iarg + 1], "run") == 0) damage_mode_ = RUN;
      else if (strcmp(arg[iarg + 1], "total") == 0) damage_mode_ = TOTAL;
      else if (strcmp(arg[iarg + 1], "joined") == 0) damage_mode_ = JOINED;
      else
        error->all(FLERR, "Compute crack/tip damage must be run, total or joined, not '{}'", arg[iarg + 1]);
      iarg += 2;
    } else if (key == "link" || key == "capture" || key == "initiation" || key == "edge") {
      args.need(iarg, 1);
      const double v = slen * args.number(iarg + 1, key.c_str());
      const bool zero_ok = key == "edge" || key == "initiation";
      if (!(zero_ok ? v >= 0.0 : v > 0.0))
        error->all(FLERR, "Compute crack/tip {} must be {}, not {}", key,
                   zero_ok ? "non-negative" : "positive", arg[iarg + 1]);
      if (key == "link") link_ = v, link_set_ = true;
      else if (key == "capture") capture_ = v, capture_set_ = true;
      else if (key == "initiation") init_len_ = v, init_set_ = true;
      else edge_ = v, edge_set_ = true;
      iarg += 2;
    } else if (key == "notch") {
      // the seed runs from the seed point (the notch tip) along the notch to this point
      args.need(iarg, 3);
      const Vec3 end(sx * args.number(iarg + 1, "notch"), sy * args.number(iarg + 2, "notch"),
                     sz * args.number(iarg + 3, "notch"));
      if (!(pericrack::norm(end - seed_) > 0.0)) args.fail("notch", "its end must differ from the seed point");
      seeds_ = pericrack::SeedLine(seed_, end);
      iarg += 4;
    } else if (key == "region") {
      args.need(iarg, 1);
      region_id_ = arg[iarg + 1];
      if (pericrack::find_region(lmp, region_id_) == nullptr)
        error->all(FLERR, "Compute crack/tip region {} does not exist", region_id_);
      iarg += 2;
    } else if (key == "direction") {
      args.need(iarg, 3);
      // a direction, not a length: lattice scaling of each component would bend it
      const Vec3 d(args.number(iarg + 1, "direction"), args.number(iarg + 2, "direction"),
                   args.number(iarg + 3, "direction"));
      if (!pericrack::unit_vector(d, dir_)) args.fail("direction", "must be a non-zero vector");
      have_dir_ = true;
      iarg += 4;
    } else if (key == "faces") {
      args.need(iarg, 1);
      const std::string f = arg[iarg + 1];
      bool ok = !f.empty() && f != "none";
      faces_[0] = faces_[1] = faces_[2] = false;
      for (char c : f) {
        if (c >= 'x' && c <= 'z') faces_[c - 'x'] = true;
        else ok = false;
      }
      if (f == "none") ok = true;
      if (!ok)
        error->all(FLERR, "Compute crack/tip faces must be a combination of x, y, z or none, not '{}'", f);
      iarg += 2;
    } else if (key == "thickness") {
      args.need(iarg, 1);
      const std::string a = arg[iarg + 1];
      if (a == "x" || a == "y" || a == "z") axis_ = a[0] - 'x';
      else if (a == "none") axis_ = -1;
      else error->all(FLERR, "Compute crack/tip thickness must be x, y, z or none, not '{}'", a);
      iarg += 2;
    } else if (key == "through") {
      args.need(iarg, 1);
      through_ = args.number(iarg + 1, "through");
      if (!(through_ > 0.0 && through_ <= 1.0))
        error->all(FLERR, "Compute crack/tip through must be in (0,1], not {}", arg[iarg + 1]);
      iarg += 2;
    } else if (key == "resample" || key == "branch") {
      args.need(iarg, 1);
      const double v = slen * args.number(iarg + 1, key.c_str());
      if (!(v > 0.0)) error->all(FLERR, "Compute crack/tip {} must be positive, not {}", key, arg[iarg + 1]);
      (key == "resample" ? resample_ : branch_) = v;
      iarg += 2;
    } else if (key == "jump") {
      args.need(iarg, 1);
      jump_ = args.number(iarg + 1, "jump");
      if (!(jump_ > 0.0)) error->all(FLERR, "Compute crack/tip jump must be positive, not {}", arg[iarg + 1]);
      iarg += 2;
    } else if (key == "rayleigh") {
      args.need(iarg, 1);
      rayleigh_ = args.number(iarg + 1, "rayleigh");    // a speed: no lattice scaling
      if (!(rayleigh_ > 0.0))
        error->all(FLERR, "Compute crack/tip rayleigh must be a positive speed, not {}", arg[iarg + 1]);
      iarg += 2;
    } else if (key == "units") {
      args.need(iarg, 1);
      iarg += 2;    // handled above
    } else {
      error->all(FLERR, "Unknown compute crack/tip keyword '{}'", key);
    }
  }

  // with thickness, distances to the seed are in-plane: a notch along the thickness only is a point
  if (axis_ >= 0 && pericrack::norm(seeds_.b - seed_) > 0.0 &&
      !(pericrack::norm(pericrack::drop_axis(seeds_.b - seed_, axis_)) > 0.0))
    args.fail("notch", fmt::format("the notch runs along the thickness axis only (thickness {}): in-plane it "
                                   "is the seed point", "xyz"[axis_]));
  cur_.tip = base_.tip = seed_;
  for (int k = 0; k < NVALUES; k++) vector[k] = 0.0;
}

ComputeCrackTip::~ComputeCrackTip()
{
  delete[] vector;
  memory->destroy(flag_);
}

void ComputeCrackTip::init()
{
  bonds_ = pericrack::PeriBonds::find(lmp);
  if (!bonds_.valid())
    error->all(FLERR, "Compute crack/tip found no PERI_NEIGH fix: it needs a peri pair style "
                      "(pair_style peri/pmb, peri/lps, ...)");
  precut_ = FixPeriPrecut::owner(lmp);
  // run damage leaves out the cuts of the peri/precut fixes: without them it would count the
  // notches and micro-cracks as damage of the run
  if (damage_mode_ == RUN && precut_ == nullptr) {
    if (had_precut_)
      error->all(FLERR, "Compute crack/tip {}: damage run, but the peri/precut fixes of earlier runs are "
                        "gone (unfix, plugin unload): their cuts would count as run damage", id);
    const std::vector<std::string> &lost = restart_precut_;
    if (!lost.empty())
      error->all(FLERR, "Compute crack/tip {}: damage run, but the restart file's peri/precut fix {} is "
                        "not defined again: define the precut fixes (in their order) after read_restart, "
                        "or its cuts count as run damage", id, lost.front());
  }
  had_precut_ = had_precut_ || precut_ != nullptr;

  region_ = nullptr;
  if (!region_id_.empty()) {
    region_ = pericrack::find_region(lmp, region_id_);
    if (region_ == nullptr) error->all(FLERR, "Compute crack/tip region {} does not exist", region_id_);
  }

  // body box (reference positions) and particle size: both fixed for the whole simulation
  double **x0 = atom->x0;
  const int *mask = atom->mask;
  double lo[4] = {1e300, 1e300, 1e300, 0.0}, hi[4] = {-1e300, -1e300, -1e300, 0.0};
  for (int i = 0; i < atom->nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    for (int k = 0; k < 3; k++) {
      lo[k] = std::min(lo[k], x0[i][k]);
      hi[k] = std::max(hi[k], x0[i][k]);
    }
    hi[3] = std::max(hi[3], atom->vfrac[i]);
  }
  double glo[4], ghi[4];
  MPI_Allreduce(lo, glo, 4, MPI_DOUBLE, MPI_MIN, world);
  MPI_Allreduce(hi, ghi, 4, MPI_DOUBLE, MPI_MAX, world);
  for (int k = 0; k < 3; k++) {
    body_lo_[k] = glo[k];
    body_hi_[k] = ghi[k];
  }
  if (group->count(igroup) == 0) error->all(FLERR, "Compute crack/tip group {} is empty", group->names[igroup]);

  const double spacing = std::cbrt(ghi[3]);    // particle spacing of a simple-cubic discretisation
  spacing_ = spacing;
  if (!link_set_) link_ = 1.5 * spacing;
  if (!capture_set_) capture_ = link_;
  if (!edge_set_) edge_ = link_;
  const double horizon = force->pair ? force->pair->cutforce : link_;
  if (!init_set_) init_len_ = horizon;
  if (resample_ < 0.0) resample_ = horizon;
  if (branch_ < 0.0) branch_ = 2.0 * horizon;
  through_n_ = 1;
  if (axis_ >= 0) {
    const int layers = 1 + static_cast<int>(std::lround((body_hi_[axis_] - body_lo_[axis_]) / spacing));
    through_n_ = std::max(1, static_cast<int>(std::ceil(through_ * layers - 1e-9)));
  }
  if (rayleigh_ < 0.0) rayleigh_ = material_rayleigh();

  if (!warned_seed_) {
    bool outside = false;
    for (int k = 0; k < 3; k++)
      if (seed_[k] < body_lo_[k] - capture_ || seed_[k] > body_hi_[k] + capture_) outside = true;
    if (outside && comm->me == 0)
      error->warning(FLERR, "Compute crack/tip {}: seed ({}, {}, {}) is outside the body of group {}",
                     id, seed_.x, seed_.y, seed_.z, group->names[igroup]);
    warned_seed_ = true;
  }
}

// Damage of local atom i with intact partner volume `intact` (PeriBonds::intact_volume):
// 1 - intact / reference partner volume. Run damage: against the partner volume left after every
// peri/precut fix's cuts, which the first peri/precut fix owns; total damage: against PERI's
// vinter, as compute damage/atom.
double ComputeCrackTip::damage_of(int i, double intact, bool run_only) const
{
  const double ref = run_only && precut_ ? precut_->reference_volume(i) : bonds_.partner_volume(i);
  if (!(ref > 0.0)) return 0.0;
  return std::min(1.0, std::max(0.0, 1.0 - intact / ref));
}

void ComputeCrackTip::compute_vector()
{
  invoked_vector = update->ntimestep;
  const double now = update->atime + (update->ntimestep - update->atimestep) * update->dt;

  // History advances once per timestep: a second call on the same step recomputes against the
  // same base (the result of the last earlier step), so it neither double counts the path nor
  // returns a stale answer after bonds were cut between two runs at the same step.
  if (update->ntimestep != step_) {
    base_ = cur_;
    step_ = update->ntimestep;
  }

  // 1. local cracked particles: ID and reference position
  std::vector<double> mine;
  if (bonds_.built()) {
    double **x0 = atom->x0;
    const int *mask = atom->mask;
    const tagint *tag = atom->tag;
    if (region_) region_->prematch();
    // the intact counts of this step, shared with the precut fixes' run damage where there are any
    const int *count = precut_ ? precut_->intact_counts() : nullptr;
    const pericrack::BondRows rows = bonds_.rows();
    for (int i = 0; i < atom->nlocal; i++) {
      if (!(mask[i] & groupbit)) continue;
      // every partner intact: zero damage, not cracked (threshold >= 0), and no volumes summed
      // (most atoms, tested before the region); else the intact volume once, for both kinds of damage
      const int n = count ? count[i] : rows.intact_count(i);
      if (n == rows.size(i)) continue;
      if (region_ && !region_->match(x0[i][0], x0[i][1], x0[i][2])) continue;
      const double intact = precut_ ? precut_->intact_volume(i, n) : bonds_.intact_volume(i);
      // joined: cracked by total damage (a pre-cut crack can carry the crack on), but only
      // particles cracked during the run can start it at the seed
      const bool total_cracked = damage_of(i, intact, damage_mode_ == RUN) > threshold_;
      if (!total_cracked) continue;
      const bool rootable = damage_mode_ != JOINED || damage_of(i, intact, true) > threshold_;
      mine.insert(mine.end(), {static_cast<double>(tag[i]), x0[i][0], x0[i][1], x0[i][2], rootable ? 1.0 : 0.0});
    }
  }

  // 2. all cracked particles on every rank (IDs travel as doubles: exact below 2^53)
  const int W = 5;    // ID, x0, rootable
  const int nprocs = comm->nprocs;
  std::vector<int> counts(nprocs), displs(nprocs, 0);
  int nmine = static_cast<int>(mine.size());
  MPI_Allgather(&nmine, 1, MPI_INT, counts.data(), 1, MPI_INT, world);
  for (int p = 1; p < nprocs; p++) displs[p] = displs[p - 1] + counts[p - 1];
  const int nall = displs[nprocs - 1] + counts[nprocs - 1];
  std::vector<double> all(std::max(nall, 1));
  MPI_Allgatherv(mine.data(), nmine, MPI_DOUBLE, all.data(), counts.data(), displs.data(), MPI_DOUBLE,
                 world);

  // 3. the same order on every rank, and one that does not depend on how IDs were assigned
  //    (create_atoms numbers sites differently on different rank counts): by x0, then ID; the
  //    cluster's tie rule (lowest index) then means the lexicographically smallest x0
  const int npts = nall / W;
  std::vector<int> order(npts);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    const double *p = &all[W * a], *q = &all[W * b];
    for (int k : {1, 2, 3, 0})
      if (p[k] != q[k]) return p[k] < q[k];
    return false;
  });
  std::vector<Vec3> pts(npts);
  std::vector<char> rootable(npts);
  for (int k = 0; k < npts; k++) {
    const double *p = &all[W * order[k]];
    pts[k] = Vec3(p[1], p[2], p[3]);
    rootable[k] = p[4] != 0.0;
  }

  const pericrack::ClusterResult cl = pericrack::seed_cluster(
      pts, seeds_, link_, capture_, have_dir_ ? &dir_ : nullptr, damage_mode_ == JOINED ? &rootable : nullptr,
      axis_);

  // 4. tip, lengths, speed, events
  const Vec3 tip = cl.tip >= 0 ? pts[cl.tip] : seed_;
  const double length = seeds_.distance(tip);    // a point seed: |tip - seed|
  const double step_len = pericrack::norm(tip - base_.tip);
  const bool timed = base_.timed && now > base_.time;
  cur_ = base_;
  cur_.tip = tip;
  cur_.path = base_.path + step_len;
  cur_.time = now;
  cur_.timed = true;
  const double speed = timed ? step_len / (now - base_.time) : 0.0;

  // 5. the path of the crack along its members: arc length of the main branch, branches; an arc
  //    increment faster than jump x c_R is a jump (coalescence with a crack ahead), not propagation
  pericrack::PathOptions po;
  po.spacing = spacing_;
  po.link = std::max(link_, spacing_);    // lattice neighbours are always linked
  po.capture = capture_;
  po.resample = resample_;
  po.branch_min = branch_;
  po.dir = have_dir_ ? &dir_ : nullptr;
  po.axis = axis_;
  po.through = through_n_;
  po.previous_root = base_.rooted ? &base_.root : nullptr;
  std::vector<Vec3> members;
  members.reserve(cl.members.size());
  member_tags_.clear();
  for (int k : cl.members) {
    members.push_back(pts[k]);
    member_tags_.push_back(static_cast<tagint>(all[W * order[k]]));
  }
  const pericrack::PathResult path = pericrack::crack_path(members, seeds_, po);
  polyline_.clear();
  for (size_t k = 0; k < path.polyline.size(); k++)
    polyline_.insert(polyline_.end(), {path.polyline[k].x, path.polyline[k].y, path.polyline[k].z, path.arc[k]});
  cur_.arc = path.length;
  if (path.found) {
    if (base_.rooted && !path.same_crack) cur_.nswitch++;
    cur_.root = path.root;
    cur_.rooted = true;
  }
  // the length found at the first invocation, or when a path first appears (the columns of a
  // crack that was not yet through the thickness appear at once), is neither propagation nor a jump
  const double gain = base_.timed && base_.arc > 0.0 ? std::max(0.0, path.length - base_.arc) : 0.0;
  const double veff = timed ? gain / (now - base_.time) : 0.0;
  const bool jump = timed && rayleigh_ > 0.0 && veff > jump_ * rayleigh_;
  if (jump) {
    cur_.jump += gain;
    cur_.njump++;
    cur_.jump_max = std::max(cur_.jump_max, gain);
  } else {
    cur_.cont += gain;
  }

  if (t_init_ < 0.0 && length > init_len_) t_init_ = now;
  if (t_edge_ < 0.0 && cl.tip >= 0) {
    for (int k = 0; k < 3; k++)
      if (faces_[k] && (tip[k] - body_lo_[k] <= edge_ || body_hi_[k] - tip[k] <= edge_)) t_edge_ = now;
  }

  vector[TIPX] = tip.x;
  vector[TIPY] = tip.y;
  vector[TIPZ] = tip.z;
  vector[LENGTH] = length;
  vector[PATH] = cur_.path;
  vector[SPEED] = speed;
  vector[NCRACK] = static_cast<double>(cl.members.size());
  vector[TINIT] = t_init_;
  vector[TEDGE] = t_edge_;
  vector[ARC] = path.length;
  vector[VCONT] = jump ? 0.0 : veff;
  vector[VEFF] = veff;
  vector[LCONT] = cur_.cont;
  vector[LJUMP] = cur_.jump;
  vector[NJUMP] = cur_.njump;
  vector[NBRANCH] = path.branches;
  vector[NBRANCHPT] = path.branch_points;
  vector[CRAYLEIGH] = rayleigh_;
  // where the macro-crack starts: its path's root, and how far along the notch from its tip
  vector[ROOTX] = path.root.x;
  vector[ROOTY] = path.root.y;
  vector[ROOTZ] = path.root.z;
  vector[ROOTALONG] = path.root_along;
  vector[ROOTSITE] = !path.found ? SITE_NONE : path.root_along <= capture_ ? SITE_TIP : SITE_FLANK;
  vector[JUMPMAX] = cur_.jump_max;
  vector[NSWITCH] = cur_.nswitch;
}

// c_R of the continuum the PMB bonds stand for (nu = 1/4, E = pi c delta^4 / 12), the smallest
// over the group's particles; 0 (no jump detection) without a PMB pair style.
double ComputeCrackTip::material_rayleigh()
{
  const pericrack::PmbCoeffs pmb = pericrack::pmb_coeffs(force->pair);
  double mine = std::numeric_limits<double>::max(), all;
  // (a plate has one material: solved again only when type or density changes from one atom to the next)
  int last_t = -1;
  double last_rho = 0.0, last_c = 0.0;
  if (pmb.kspring)
    for (int i = 0; i < atom->nlocal; i++) {
      if (!(atom->mask[i] & groupbit)) continue;
      const int t = atom->type[i];
      if (t != last_t || atom->rmass[i] != last_rho) {
        const double delta = pmb.cut[t][t];
        const double young = pericrack::pmb::young_modulus(pmb.kspring[t][t], delta);
        last_c = pericrack::pmb::rayleigh_speed(young, pericrack::pmb::POISSON, atom->rmass[i]);    // rmass: density
        last_t = t;
        last_rho = atom->rmass[i];
      }
      mine = std::min(mine, last_c);
    }
  MPI_Allreduce(&mine, &all, 1, MPI_DOUBLE, MPI_MIN, world);
  return pmb.kspring && all < std::numeric_limits<double>::max() ? all : 0.0;
}

// Membership of the tracked crack, per local atom, as of the latest invocation.
void ComputeCrackTip::compute_peratom()
{
  invoked_peratom = update->ntimestep;
  if (invoked_vector != update->ntimestep) compute_vector();
  if (atom->nmax > nmax_) {
    memory->destroy(flag_);
    nmax_ = atom->nmax;
    memory->create(flag_, nmax_, "crack/tip:flag");
    vector_atom = flag_;
  }
  const int nlocal = atom->nlocal;
  for (int i = 0; i < nlocal; i++) flag_[i] = 0.0;
  for (tagint t : member_tags_) {
    const int i = atom->map(t);
    if (i >= 0 && i < nlocal) flag_[i] = 1.0;
  }
}

// The main branch of the latest invocation as local rows (on rank 0 only: every rank has it).
void ComputeCrackTip::compute_local()
{
  invoked_local = update->ntimestep;
  if (invoked_vector != update->ntimestep) compute_vector();
  const int rows = comm->me == 0 ? static_cast<int>(polyline_.size() / 4) : 0;
  size_local_rows = rows;
  local_rows_.resize(std::max(rows, 1));
  for (int k = 0; k < rows; k++) local_rows_[k] = &polyline_[4 * k];
  array_local = local_rows_.data();
}

double ComputeCrackTip::memory_usage()
{
  return NVALUES * sizeof(double) + polyline_.size() * sizeof(double);
}
