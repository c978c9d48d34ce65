/* fix peri/precut: cut every peridynamic bond whose reference segment crosses a crack rectangle.
   Geometry lives in geometry/ (pure, unit-tested); PERI internals are reached via PeriBonds. */
#include "fix_peri_precut.h"

#include "geometry/crack_file.h"
#include "geometry/crack_grid.h"
#include "geometry/crack_population.h"
#include "host/fixes.h"
#include "host/peri_bonds.h"
#include "host/style_args.h"
#include "host/style_units.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "force.h"
#include "memory.h"
#include "modify.h"
#include "neighbor.h"
#include "pair.h"
#include "region.h"
#include "update.h"
#include "utils.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

using namespace LAMMPS_NS;
using namespace FixConst;
using pericrack::CrackRect;
using pericrack::Vec3;

static const char *const TOP_KEYWORDS[] = {"plane", "segment", "file", "random", "write",
                                           "damage", "units", "every", "wvolume"};

static bool is_top_keyword(const char *w)
{
  for (const char *k : TOP_KEYWORDS)
    if (strcmp(w, k) == 0) return true;
  return false;
}

FixPeriPrecut::FixPeriPrecut(LAMMPS *lmp, int narg, char **arg) : Fix(lmp, narg, arg)
{
  if (!atom->peri_flag || !atom->vfrac_flag)
    error->all(FLERR, "Fix peri/precut requires atom_style peri");
  if (narg < 4) error->all(FLERR, "Illegal fix peri/precut command: no crack given");

  vector_flag = 1;
  size_vector = 3;
  global_freq = 1;
  extvector = 0;
  peratom_flag = 1;
  size_peratom_cols = 2;
  nevery = 1;
  peratom_freq = 1;
  restart_global = 1;
  restart_peratom = 1;
  maxexchange = NCOL;

  double scales[3];
  pericrack::units_scale(lmp, narg, arg, 3, "Fix peri/precut", scales,
                         {"plane", "segment", "random"});
  const double scale = scales[0];    // PERI needs a cubic lattice: one spacing for all lengths

  pericrack::Args args(lmp, narg, arg, "Fix peri/precut");    // damage, units, every: once each
  std::vector<std::string> writes;
  int iarg = 3;
  auto num = [&](int k) { return args.number(k, arg[iarg]); };
  while (iarg < narg) {
    const std::string key = arg[iarg];
    if (key == "damage" || key == "units" || key == "every" || key == "wvolume") args.once(key);
    if (key == "plane") {
      args.need(iarg, 11);
      double v[11];
      for (int k = 0; k < 11; k++) v[k] = num(iarg + 1 + k);
      CrackRect c;
      const std::string err = pericrack::make_plane(Vec3(scale * v[0], scale * v[1], scale * v[2]),
          Vec3(v[3], v[4], v[5]), Vec3(v[6], v[7], v[8]), scale * v[9], scale * v[10], c);
      if (!err.empty()) error->all(FLERR, "Fix peri/precut plane #{}: {}", cracks_.size() + 1, err);
      cracks_.push_back(c);
      iarg += 12;
    } else if (key == "segment") {
      args.need(iarg, 6);
      double v[6];
      for (int k = 0; k < 6; k++) v[k] = scale * num(iarg + 1 + k);
      CrackRect c;
      const std::string err = pericrack::make_segment(v[0], v[1], v[2], v[3], v[4], v[5], c);
      if (!err.empty()) error->all(FLERR, "Fix peri/precut segment #{}: {}", cracks_.size() + 1, err);
      cracks_.push_back(c);
      iarg += 7;
    } else if (key == "file") {
      args.need(iarg, 1);
      read_file(arg[iarg + 1]);
      iarg += 2;
    } else if (key == "random") {
      iarg = parse_random(iarg, narg, arg, scale);
    } else if (key == "write") {
      args.need(iarg, 1);
      writes.emplace_back(arg[iarg + 1]);
      iarg += 2;
    } else if (key == "damage") {
      args.need(iarg, 1);
      if (strcmp(arg[iarg + 1], "count") == 0) ignore_damage = false;
      else if (strcmp(arg[iarg + 1], "ignore") == 0) ignore_damage = true;
      else error->all(FLERR, "Fix peri/precut damage must be count or ignore, not '{}'", arg[iarg + 1]);
      iarg += 2;
    } else if (key == "wvolume") {
      args.need(iarg, 1);
      wvolume_all = args.one_of(iarg + 1, "wvolume", {"intact", "all"}) == 1;
      iarg += 2;
    } else if (key == "units") {
      args.need(iarg, 1);
      iarg += 2;    // handled above
    } else if (key == "every") {
      args.need(iarg, 1);
      nevery = utils::inumeric(FLERR, arg[iarg + 1], false, lmp);
      if (nevery <= 0) error->all(FLERR, "Fix peri/precut every must be a positive integer");
      peratom_freq = nevery;
      iarg += 2;
    } else {
      error->all(FLERR, "Unknown fix peri/precut keyword '{}'", key);
    }
  }
  if (cracks_.empty()) error->all(FLERR, "Fix peri/precut defines no crack");
  for (const auto &name : writes) write_file(name);
  // LAMMPS calls no method of a fix defined between runs until a run's set-up: `run N pre no`
  // skips it, and the cracks would never be cut
  if (update->first_update && comm->me == 0)
    error->warning(FLERR, "Fix peri/precut {} is defined after a run: it cuts in the next run's set-up, "
                          "so that run must not use 'pre no'", id);

  grow_arrays(atom->nmax);
  atom->add_callback(Atom::GROW);
  atom->add_callback(Atom::RESTART);
  for (int i = 0; i < atom->nlocal; i++) {
    for (int k = 0; k < NOUT; k++) out[i][k] = 0.0;
    for (int k = 0; k < NWORK; k++) work[i][k] = 0.0;
  }
}

FixPeriPrecut::~FixPeriPrecut()
{
  atom->delete_callback(id, Atom::GROW);
  atom->delete_callback(id, Atom::RESTART);
  memory->destroy(out);
  memory->destroy(work);
}

int FixPeriPrecut::setmask()
{
  return PRE_FORCE | MIN_PRE_FORCE | END_OF_STEP;
}

/* random count N|density RHO region RID length L [Lmax] z zlo zhi seed S
          [angle amin amax] [spacing D] [exclude RID] [attempts N] [crossing yes|no] */
int FixPeriPrecut::parse_random(int iarg, int narg, char **arg, double scale)
{
  pericrack::PopulationSpec spec;
  const int first = iarg;
  if (iarg + 2 >= narg) error->all(FLERR, "Fix peri/precut random needs count N or density RHO");
  double density = -1.0;
  if (strcmp(arg[iarg + 1], "count") == 0) {
    spec.count = utils::bnumeric(FLERR, arg[iarg + 2], false, lmp);
    if (spec.count <= 0) error->all(FLERR, "Fix peri/precut random count must be positive");
  } else if (strcmp(arg[iarg + 1], "density") == 0) {
    density = utils::numeric(FLERR, arg[iarg + 2], false, lmp) / (scale * scale);
    if (!(density > 0.0)) error->all(FLERR, "Fix peri/precut random density must be positive");
  } else {
    error->all(FLERR, "Fix peri/precut random expects count or density, not '{}'", arg[iarg + 1]);
  }
  iarg += 3;

  Region *region = nullptr;
  std::vector<Region *> excluded;
  bool have_len = false, have_z = false, have_seed = false;
  const pericrack::Args args(lmp, narg, arg, "Fix peri/precut random");
  auto need = [&](int n) { args.need(iarg, n); };
  auto num = [&](int k) { return args.number(k, arg[iarg]); };
  auto find_region = [&](const char *name) {
    Region *r = pericrack::find_region(lmp, name);
    if (r == nullptr) error->all(FLERR, "Fix peri/precut random: region {} does not exist", name);
    return r;
  };
  while (iarg < narg && !is_top_keyword(arg[iarg])) {
    const std::string key = arg[iarg];
    if (key == "region") {
      need(1);
      region = find_region(arg[iarg + 1]);
      iarg += 2;
    } else if (key == "length") {
      need(1);
      spec.len_lo = spec.len_hi = scale * num(iarg + 1);
      iarg += 2;
      if (iarg < narg && utils::is_double(arg[iarg])) spec.len_hi = scale * num(iarg++);
      if (!(spec.len_lo > 0.0) || spec.len_hi < spec.len_lo)
        error->all(FLERR, "Fix peri/precut random length must be positive (and Lmin <= Lmax)");
      have_len = true;
    } else if (key == "angle") {
      need(2);
      spec.ang_lo = num(iarg + 1);
      spec.ang_hi = num(iarg + 2);
      if (spec.ang_hi < spec.ang_lo) error->all(FLERR, "Fix peri/precut random angle needs amin <= amax");
      iarg += 3;
    } else if (key == "z") {
      need(2);
      spec.zlo = scale * num(iarg + 1);
      spec.zhi = scale * num(iarg + 2);
      if (spec.zhi <= spec.zlo) error->all(FLERR, "Fix peri/precut random z needs zlo < zhi");
      have_z = true;
      iarg += 3;
    } else if (key == "seed") {
      need(1);
      const bigint s = utils::bnumeric(FLERR, arg[iarg + 1], false, lmp);
      if (s <= 0) error->all(FLERR, "Fix peri/precut random seed must be a positive integer");
      spec.seed = static_cast<uint64_t>(s);
      have_seed = true;
      iarg += 2;
    } else if (key == "spacing") {
      need(1);
      spec.spacing = scale * num(iarg + 1);
      if (spec.spacing < 0.0) error->all(FLERR, "Fix peri/precut random spacing must be >= 0");
      iarg += 2;
    } else if (key == "exclude") {
      need(1);
      excluded.push_back(find_region(arg[iarg + 1]));
      iarg += 2;
    } else if (key == "attempts") {
      need(1);
      spec.max_attempts = utils::bnumeric(FLERR, arg[iarg + 1], false, lmp);
      if (spec.max_attempts <= 0) error->all(FLERR, "Fix peri/precut random attempts must be positive");
      iarg += 2;
    } else if (key == "crossing") {
      need(1);
      if (strcmp(arg[iarg + 1], "yes") == 0) spec.allow_crossing = true;
      else if (strcmp(arg[iarg + 1], "no") == 0) spec.allow_crossing = false;
      else error->all(FLERR, "Fix peri/precut random crossing must be yes or no, not '{}'", arg[iarg + 1]);
      iarg += 2;
    } else {
      error->all(FLERR, "Unknown fix peri/precut random keyword '{}'", key);
    }
  }
  if (!region) error->all(FLERR, "Fix peri/precut random needs a region");
  if (!have_len || !have_z || !have_seed)
    error->all(FLERR, "Fix peri/precut random needs length, z and seed keywords");
  if (!region->bboxflag)
    error->all(FLERR, "Fix peri/precut random: region {} has no bounding box", region->id);
  region->prematch();
  for (Region *r : excluded) r->prematch();
  spec.box_lo[0] = region->extent_xlo;
  spec.box_hi[0] = region->extent_xhi;
  spec.box_lo[1] = region->extent_ylo;
  spec.box_hi[1] = region->extent_yhi;

  auto inside = [&](double x, double y, double z) { return region->match(x, y, z) != 0; };
  auto in_excluded = [&](double x, double y, double z) {
    for (Region *r : excluded)
      if (r->match(x, y, z)) return true;
    return false;
  };
  if (density > 0.0) {
    const double area = pericrack::region_area_2d(spec, inside, 0.5 * (spec.zlo + spec.zhi));
    // bounded before the conversion: a huge density would overflow the count
    if (!(density * area <= static_cast<double>(pericrack::POPULATION_MAX_COUNT)))
      error->all(FLERR, "Fix peri/precut random density {:.6g} gives {:.6g} micro-cracks in region {}, which "
                 "is above the most micro-cracks one population may have ({})", density * scale * scale,
                 density * area, region->id, pericrack::POPULATION_MAX_COUNT);
    spec.count = std::lround(density * area);
    if (comm->me == 0)
      utils::logmesg(lmp, "fix peri/precut: region {} xy area {:.6g}, density {:.6g} -> {} micro-cracks\n",
                     region->id, area, density, spec.count);
    if (spec.count == 0) {
      error->warning(FLERR, "Fix peri/precut random: density gives no micro-crack in region {}", region->id);
      return iarg;
    }
  }
  const double t0 = MPI_Wtime();
  pericrack::PopulationResult res = pericrack::place_population(spec, cracks_, inside, in_excluded);
  if (!res.error.empty())
    error->all(FLERR, "Fix peri/precut random (argument {}): {}", first - 2, res.error);
  if (comm->me == 0)
    utils::logmesg(lmp, "fix peri/precut: placed {} micro-cracks in {} attempts in {:.3f} s\n",
                   res.cracks.size(), res.attempts, MPI_Wtime() - t0);
  cracks_.insert(cracks_.end(), res.cracks.begin(), res.cracks.end());
  return iarg;
}

void FixPeriPrecut::read_file(const std::string &name)
{
  std::string text;
  int ok = 1;
  if (comm->me == 0) {
    std::ifstream in(name);
    if (!in) ok = 0;
    std::stringstream ss;
    if (ok && !(ss << in.rdbuf())) ok = -1;    // opens, but cannot be read (a directory)
    text = ss.str();
  }
  MPI_Bcast(&ok, 1, MPI_INT, 0, world);
  if (ok == 0) error->all(FLERR, "Fix peri/precut cannot open crack file {}", name);
  if (ok < 0) error->all(FLERR, "Fix peri/precut cannot read crack file {} (a directory?)", name);
  int len = static_cast<int>(text.size());
  MPI_Bcast(&len, 1, MPI_INT, 0, world);
  text.resize(len);
  MPI_Bcast(&text[0], len, MPI_CHAR, 0, world);
  std::vector<CrackRect> got;
  const std::string err = pericrack::parse_crack_text(text, got);
  if (!err.empty()) error->all(FLERR, "Fix peri/precut crack file {} {}", name, err);
  if (got.empty()) error->warning(FLERR, "Fix peri/precut crack file {} defines no crack", name);
  cracks_.insert(cracks_.end(), got.begin(), got.end());
}

void FixPeriPrecut::write_file(const std::string &name) const
{
  int ok = 1;
  if (comm->me == 0) {
    FILE *fp = fopen(name.c_str(), "w");
    if (!fp) ok = 0;
    else {
      fprintf(fp, "# fix %s peri/precut: %zu cracks, box units\n", id, cracks_.size());
      for (const auto &c : cracks_) fprintf(fp, "%s\n", pericrack::format_crack(c).c_str());
      if (fclose(fp) != 0) ok = 0;
    }
  }
  MPI_Bcast(&ok, 1, MPI_INT, 0, world);
  if (!ok) error->all(FLERR, "Fix peri/precut cannot write crack file {}", name);
}

void FixPeriPrecut::init()
{
  pericrack::require_verlet(lmp, "Fix peri/precut");
  if (force->pair == nullptr || force->pair_match("^peri", 0) == nullptr)
    error->all(FLERR, "Fix peri/precut requires a peri pair style (pair_style peri/pmb)");
  if (force->pair_match("^peri/pmb", 0) == nullptr && !pericrack::state_based(force->pair))
    error->all(FLERR, "Fix peri/precut supports pair_style peri/pmb, peri/pmb/omp, peri/pmb/fast, "
                      "peri/lps, peri/lps/omp, peri/ves and peri/eps, not {}", force->pair_style);
  // one convention for the weighted volume: the first fix recomputes it for every fix's cuts
  for (auto *f : pericrack::fixes_of<FixPeriPrecut>(lmp))
    if (f->wvolume_all != wvolume_all)
      error->all(FLERR, "Fix peri/precut {}: wvolume {} differs from fix {}'s wvolume {}: the weighted "
                        "volume has one convention for all cuts", id, wvolume_all ? "all" : "intact", f->id,
                 f->wvolume_all ? "all" : "intact");
  bonds = pericrack::PeriBonds::find(lmp);
  if (!bonds.valid())
    error->all(FLERR, "Fix peri/precut found no PERI_NEIGH fix (the peri pair style adds it)");
  owner_ = owner(lmp);
  // A new pair_style deletes PERI's bond fix and the next run builds intact families: the cuts
  // (and every bond broken so far) are gone. Cut again rather than go on without the cracks.
  if (applied && !bonds.built()) {
    if (comm->me == 0)
      error->warning(FLERR, "Fix peri/precut {}: the bond families were rebuilt (pair_style "
                            "redefined); cutting again; bonds broken in earlier runs are intact again", id);
    applied = false;
    ref_ready = false;
  }
  if (this == owner_ && applied && !ref_ready && comm->me == 0) {
    if (restored)
      error->warning(FLERR, "Fix peri/precut {}: first peri/precut fix now, but not before the restart "
                            "(define the fixes in the same order); run damage is measured from the "
                            "bonds intact now", id);
    else
      error->warning(FLERR, "Fix peri/precut {}: the first peri/precut fix was removed (unfix): this "
                            "one owns the run damage now, measured from the bonds intact now", id);
  }
}

FixPeriPrecut *FixPeriPrecut::owner(LAMMPS *lmp) { return pericrack::first_fix_of<FixPeriPrecut>(lmp); }

// Before the setup force evaluation: on the first run the bond families do not exist yet
// (FixPeriNeigh builds them in its setup(), after every other fix's), so build them here. The
// owner (the first peri/precut fix) makes every peri/precut fix cut now and takes the reference
// of the run damage before that force evaluation: it may already break bonds (the stock pair
// style of 4Jul2026 breaks in a run's first evaluation, 29Sep2021 in any run's but the first),
// and those are damage of the run.
void FixPeriPrecut::setup_pre_force(int vflag)
{
  if (this == owner_) {
    for (int i = 0; i < atom->nlocal; i++) work[i][VCOUNT] = -1.0;    // volumes may have been set
    for (auto *f : pericrack::fixes_of<FixPeriPrecut>(lmp))
      if (!f->applied) f->apply_cuts(vflag);
    settle_cuts();
  }
  if (!applied) apply_cuts(vflag);
}

// After the setup force evaluation: the run damage of the bonds it broke.
void FixPeriPrecut::setup(int)
{
  if (this == owner_) refresh_run_damage();
  update_run_damage();
}

void FixPeriPrecut::end_of_step()
{
  update_run_damage();
}

void FixPeriPrecut::apply_cuts(int vflag)
{
  if (!bonds.built()) {
    bonds.build(vflag);
    warn_moved_body();
  }
  MPI_Barrier(world);
  const double t_start = MPI_Wtime();

  const int nlocal = atom->nlocal, nall = nlocal + atom->nghost;
  double **x0 = atom->x0;
  double *vfrac = atom->vfrac;
  tagint *tag = atom->tag;
  int *mask = atom->mask;
  const bool periodic = domain->xperiodic || domain->yperiodic || domain->zperiodic;

  // index the cracks over the reference positions this rank can see
  Vec3 lo(1e300, 1e300, 1e300), hi(-1e300, -1e300, -1e300);
  for (int i = 0; i < nall; i++) {
    lo = Vec3(std::min(lo.x, x0[i][0]), std::min(lo.y, x0[i][1]), std::min(lo.z, x0[i][2]));
    hi = Vec3(std::max(hi.x, x0[i][0]), std::max(hi.y, x0[i][1]), std::max(hi.z, x0[i][2]));
  }
  const double reach = force->pair->cutforce * (1.0 + 1e-9);
  const long cells_cap = std::max<long>(1024, 8L * std::max(nall, 1));
  pericrack::CrackGrid grid(cracks_, lo, hi, reach, cells_cap);

  // Each bond between two local atoms is tested once, from its lower-ID end, and both halves
  // are cut there; a bond to a ghost is tested by both ranks. Both ends' sides are computed from
  // the reference positions themselves and the crossing from the lower-ID end, so every rank
  // reaches the same verdict bit for bit.
  std::vector<int> used(cracks_.size(), 0), near;
  std::vector<double> side_i, cutvol(nlocal, 0.0);
  // the bonds of one atom still to test, as arrays so the side test over them vectorises
  std::vector<int> slot, other;
  std::vector<double> bx, by, bz, sd;
  std::vector<char> cut;
  double ncut_local = 0.0;
  for (int i = 0; i < nlocal; i++) {
    const Vec3 xi(x0[i][0], x0[i][1], x0[i][2]);
    const int *cand;
    int ncand;
    grid.candidates(xi, cand, ncand);
    near.clear();    // a crack that cuts a bond of i passes within one bond length of x0_i
    side_i.clear();
    for (int k = 0; k < ncand; k++)
      if (pericrack::distance(cracks_[cand[k]], xi) <= reach) {
        near.push_back(cand[k]);
        side_i.push_back(pericrack::signed_distance(cracks_[cand[k]], xi));
      }
    if (near.empty() && !periodic) continue;

    slot.clear();
    other.clear();
    bx.clear();
    by.clear();
    bz.clear();
    bonds.each_intact(i, [&](int jj, int j, double) {
      if (j < 0 || (j < nlocal && tag[j] < tag[i])) return;
      if (!(mask[i] & groupbit) && !(mask[j] & groupbit)) return;
      slot.push_back(jj);
      other.push_back(j);
      bx.push_back(x0[j][0]);
      by.push_back(x0[j][1]);
      bz.push_back(x0[j][2]);
    });
    const int nb = static_cast<int>(slot.size());
    cut.assign(nb, 0);
    sd.resize(nb);
    if (periodic) {
      for (int b = 0; b < nb; b++) {
        // the bond as seen from its lower-ID end and that end's nearest image of the other
        const int j = other[b];
        const int lo = tag[i] < tag[j] ? i : j, hi = tag[i] < tag[j] ? j : i;
        double d[3] = {x0[hi][0] - x0[lo][0], x0[hi][1] - x0[lo][1], x0[hi][2] - x0[lo][2]};
        pericrack::minimum_image(domain, d[0], d[1], d[2]);
        const Vec3 p(x0[lo][0], x0[lo][1], x0[lo][2]), q(p.x + d[0], p.y + d[1], p.z + d[2]);
        const int *pc;
        int npc;
        grid.candidates(p, pc, npc);
        for (int k = 0; k < npc; k++)
          if (pericrack::cuts(cracks_[pc[k]], p, q)) used[pc[k]] = cut[b] = 1;
      }
    } else {
      for (size_t m = 0; m < near.size(); m++) {
        const pericrack::CrackRect &k = cracks_[near[m]];
        const double si = side_i[m];
        // tight loop first (vectorises): the other end's signed distance, kept when it is on
        // the other side; the rare straddling bonds are then tested against the rectangle
        const bool i_plus = si >= 0.0;
        for (int b = 0; b < nb; b++) sd[b] = pericrack::signed_distance(k, Vec3(bx[b], by[b], bz[b]));
        for (int b = 0; b < nb; b++) {
          const double sj = sd[b];
          if ((sj >= 0.0) == i_plus) continue;
          const Vec3 xj(bx[b], by[b], bz[b]);
          // the crossing is computed from the lower-ID end, so every rank agrees bit for bit
          if (tag[i] < tag[other[b]] ? pericrack::crossing_inside(k, xi, xj, si, sj)
                                     : pericrack::crossing_inside(k, xj, xi, sj, si))
            used[near[m]] = cut[b] = 1;
        }
      }
    }
    for (int b = 0; b < nb; b++) {
      if (!cut[b]) continue;
      const int j = other[b];
      bonds.break_bond(i, slot[b]);    // both halves where j is local
      cutvol[i] += vfrac[j];
      if (tag[i] < tag[j]) ncut_local += 1.0;
      if (j < nlocal) cutvol[j] += vfrac[i];
    }
  }
  for (int i = 0; i < nlocal; i++) {
    const double vinter = bonds.partner_volume(i);
    out[i][INIT] = vinter > 0.0 ? cutvol[i] / vinter : 0.0;
    out[i][RUN] = 0.0;
    work[i][CUT] = cutvol[i];
  }
  pending = true;

  MPI_Allreduce(&ncut_local, &bonds_cut, 1, MPI_DOUBLE, MPI_SUM, world);
  const double t_cut = MPI_Wtime() - t_start;
  std::vector<int> used_all(used.size(), 0);
  if (!used.empty())
    MPI_Allreduce(used.data(), used_all.data(), static_cast<int>(used.size()), MPI_INT, MPI_MAX, world);
  applied = true;

  // warnings: cracks away from the body, cracks that cut nothing
  double blo[3] = {lo.x, lo.y, lo.z}, bhi[3] = {hi.x, hi.y, hi.z}, glo[3], ghi[3];
  MPI_Allreduce(blo, glo, 3, MPI_DOUBLE, MPI_MIN, world);
  MPI_Allreduce(bhi, ghi, 3, MPI_DOUBLE, MPI_MAX, world);
  long outside = 0, unused = 0;
  std::string first_unused;
  for (size_t c = 0; c < cracks_.size(); c++) {
    const Vec3 a = cracks_[c].lo(), b = cracks_[c].hi();
    if (a.x > ghi[0] || a.y > ghi[1] || a.z > ghi[2] || b.x < glo[0] || b.y < glo[1] || b.z < glo[2])
      outside++;
    if (!used_all[c]) {
      if (unused < 5) first_unused += " " + std::to_string(c + 1);
      unused++;
    }
  }
  unused_cracks = static_cast<double>(unused);
  if (comm->me == 0) {
    utils::logmesg(lmp, "fix peri/precut: {} cracks cut {} bonds in {:.3f} s\n", cracks_.size(),
                   static_cast<bigint>(bonds_cut), t_cut);
    if (outside) error->warning(FLERR, "Fix peri/precut: {} crack(s) lie outside the body", outside);
    if (unused)
      error->warning(FLERR, "Fix peri/precut: {} crack(s) cut no bond (first:{})", unused, first_unused);
  }
}

// The cracks are placed on PERI's reference positions x0 (where the atoms were created or read),
// the frame of every other PERI quantity (contact distances, LPS's weighted volume); PERI builds the
// bonds from the positions at the first run. When the body moved in between (displace_atoms,
// change_box, a velocity run without PERI), the two frames differ: say so.
void FixPeriPrecut::warn_moved_body()
{
  double mine = 0.0, all = 0.0;
  for (int i = 0; i < atom->nlocal; i++)
    for (int k = 0; k < 3; k++) mine = std::max(mine, std::fabs(atom->x[i][k] - atom->x0[i][k]));
  MPI_Allreduce(&mine, &all, 1, MPI_DOUBLE, MPI_MAX, world);
  const double reach = force->pair->cutforce;
  if (comm->me == 0 && all > 1e-6 * reach)
    error->warning(FLERR, "Fix peri/precut {}: the atoms moved by up to {:.6g} between their creation and "
                          "the first run (displace_atoms, change_box, ...): the cracks are placed on the "
                          "creation positions (PERI's x0), the bonds are built from the current ones; "
                          "give the crack coordinates in the creation frame", id, all);
}

// The owner, in setup: fold the cuts made in this setup (by any peri/precut fix) into the one
// reference volume of the run damage and, for `damage ignore`, into PERI's partner volume vinter.
void FixPeriPrecut::settle_cuts()
{
  const std::vector<FixPeriPrecut *> fixes = pericrack::fixes_of<FixPeriPrecut>(lmp);
  std::vector<FixPeriPrecut *> cut_now;
  for (auto *f : fixes)
    if (f->pending) cut_now.push_back(f);
  if (cut_now.empty() && ref_ready) return;
  bool any_ignore = false;
  for (auto *f : fixes) any_ignore = any_ignore || f->ignore_damage;
  for (int i = 0; i < atom->nlocal; i++) {
    double *s = work[i];
    if (!ref_ready) {
      // summed like the run damage will be, so the run damage is exactly 0 until a bond breaks
      s[REF] = intact_volume(i, bonds.intact_count(i));
      if (any_ignore) {
        double counted = 0.0;    // partner volume cut by `damage count` fixes
        for (auto *f : fixes)
          if (!f->ignore_damage) counted += f->work[i][CUT];
        bonds.set_partner_volume(i, counted > 0.0 ? s[REF] + counted : s[REF]);
      }
    } else {    // a fix added after an earlier run: bonds broken in that run stay run damage
      for (auto *f : cut_now) {
        s[REF] -= f->work[i][CUT];
        if (f->ignore_damage) bonds.set_partner_volume(i, bonds.partner_volume(i) - f->work[i][CUT]);
      }
    }
    s[NINTACT] = -1.0;    // refresh every atom's run damage next
  }
  for (auto *f : cut_now) f->pending = false;
  ref_ready = true;
  // the state-based styles' weighted volume: summed at the build over all bonds; with `wvolume
  // intact` the cut bonds never existed
  if (!cut_now.empty() && !wvolume_all && pericrack::state_based(force->pair)) bonds.recompute_weighted_volume();
}

// The owner's run damage, 1 - intact partner volume / reference volume. Bonds break only from
// intact to broken, so an atom whose count of intact partners is the same as at the last refresh
// has the same damage: only the (few) others pay for the volumes.
void FixPeriPrecut::refresh_run_damage()
{
  refreshed_step = update->ntimestep;
  if (!ref_ready) return;
  const int *count = intact_counts();
  for (int i = 0; i < atom->nlocal; i++) {
    double *s = work[i];
    const int n = count[i];
    if (n == static_cast<int>(s[NINTACT])) continue;
    s[NINTACT] = n;
    out[i][RUN] = s[REF] > 0.0 ? std::min(1.0, std::max(0.0, 1.0 - intact_volume(i, n) / s[REF])) : 0.0;
  }
}

double FixPeriPrecut::intact_volume(int i, int count)
{
  double *s = work[i];
  if (static_cast<int>(s[VCOUNT]) != count) {
    s[VINTACT] = bonds.intact_volume(i);
    s[VCOUNT] = count;
  }
  return s[VINTACT];
}

// Within a step of a run bonds break only in the force evaluation, before any reader: a count
// made later in the same step, with the same atoms (no re-neighbouring since), is current.
const int *FixPeriPrecut::intact_counts()
{
  const int nlocal = atom->nlocal;
  if (update->setupflag || counted_step_ != update->ntimestep || counted_builds_ != neighbor->ncalls ||
      counts_.size() != static_cast<size_t>(nlocal)) {
    counts_.resize(nlocal);
    for (int i = 0; i < nlocal; i++) counts_[i] = bonds.intact_count(i);
    counted_step_ = update->setupflag ? -1 : update->ntimestep;
    counted_builds_ = neighbor->ncalls;
  }
  return counts_.data();
}

// Every fix's per-atom column 2 is the owner's run damage (computed once per step, by the owner).
void FixPeriPrecut::update_run_damage()
{
  if (!applied || owner_ == nullptr) return;
  if (owner_->refreshed_step != update->ntimestep) owner_->refresh_run_damage();
  if (this == owner_) return;
  for (int i = 0; i < atom->nlocal; i++) out[i][RUN] = owner_->out[i][RUN];
}

double FixPeriPrecut::compute_vector(int n)
{
  if (n == 0) return bonds_cut;
  if (n == 1) return static_cast<double>(cracks_.size());
  return unused_cracks;
}

void FixPeriPrecut::write_restart(FILE *fp)
{
  if (comm->me != 0) return;
  double list[5] = {applied ? 1.0 : 0.0, bonds_cut, unused_cracks, static_cast<double>(cracks_.size()),
                    ref_ready ? 1.0 : 0.0};
  int size = sizeof(list);
  fwrite(&size, sizeof(int), 1, fp);
  fwrite(list, sizeof(double), 5, fp);
}

void FixPeriPrecut::restart(char *buf)
{
  auto *list = reinterpret_cast<double *>(buf);
  applied = list[0] != 0.0;
  restored = true;
  bonds_cut = list[1];
  unused_cracks = list[2];
  ref_ready = list[4] != 0.0;
  if (static_cast<size_t>(list[3]) != cracks_.size() && comm->me == 0)
    error->warning(FLERR, "Fix peri/precut: the restart file was cut with {} cracks, this command "
                          "defines {}; the cuts of the restart file are kept", static_cast<long>(list[3]),
                   cracks_.size());
}

double FixPeriPrecut::memory_usage()
{
  return static_cast<double>(NCOL) * atom->nmax * sizeof(double);
}

void FixPeriPrecut::grow_arrays(int nmax)
{
  memory->grow(out, nmax, NOUT, "peri/precut:out");
  memory->grow(work, nmax, NWORK, "peri/precut:work");
  array_atom = out;
}

// The first n per-atom columns of atom i (the output, then the work columns) into buf, and back:
// all NCOL of them move with an atom, the first NSTATE go into a restart.
int FixPeriPrecut::pack_columns(int i, double *buf, int n) const
{
  for (int k = 0; k < n; k++) buf[k] = k < NOUT ? out[i][k] : work[i][k - NOUT];
  return n;
}

int FixPeriPrecut::unpack_columns(int i, const double *buf, int n)
{
  for (int k = 0; k < n; k++) (k < NOUT ? out[i][k] : work[i][k - NOUT]) = buf[k];
  return n;
}

void FixPeriPrecut::copy_arrays(int i, int j, int)
{
  double row[NCOL];
  unpack_columns(j, row, pack_columns(i, row, NCOL));
}

int FixPeriPrecut::pack_exchange(int i, double *buf)
{
  return pack_columns(i, buf, NCOL);
}

int FixPeriPrecut::unpack_exchange(int nlocal, double *buf)
{
  return unpack_columns(nlocal, buf, NCOL);
}

int FixPeriPrecut::pack_restart(int i, double *buf)
{
  buf[0] = NSTATE + 1;    // LAMMPS convention: count of values including this one
  return 1 + pack_columns(i, buf + 1, NSTATE);
}

void FixPeriPrecut::unpack_restart(int nlocal, int nth)
{
  double **extra = atom->extra;
  int m = 0;
  for (int i = 0; i < nth; i++) m += static_cast<int>(extra[nlocal][m]);
  unpack_columns(nlocal, &extra[nlocal][m + 1], NSTATE);
  work[nlocal][VCOUNT] = -1.0;    // the intact-volume cache is found again
}
