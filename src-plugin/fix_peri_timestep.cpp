#include "fix_peri_timestep.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "force.h"
#include "group.h"
#include "lattice.h"
#include "modify.h"
#include "pair.h"
#include "update.h"

#include "lps/lps.h"
#include "pmb/pmb.h"
#include "guard/state_scan.h"
#include "host/style_args.h"

#include <cmath>
#include <algorithm>
#include <cstring>
#include <limits>

using namespace LAMMPS_NS;
using namespace FixConst;

namespace {
constexpr int RESTART_VERSION = 2;
constexpr double INF = std::numeric_limits<double>::infinity();
}    // namespace

/* fix ID group peri/timestep [set F] [limit F] [action error|warn] [finite N] [speed V] */
FixPeriTimestep::FixPeriTimestep(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), dt_crit(INF)
{
  if (!atom->peri_flag) error->all(FLERR, "Fix peri/timestep requires atom style peri");
  vector_flag = 1;
  size_vector = 3;
  global_freq = 1;
  extvector = 0;
  restart_global = 1;

  pericrack::Args args(lmp, narg, arg, "Fix peri/timestep");
  for (int iarg = 3; iarg < narg; iarg += 2) {
    const char *key = arg[iarg];
    args.once(key);
    if (iarg + 1 >= narg) error->all(FLERR, "Illegal fix peri/timestep command: keyword {} needs a value", key);
    const char *val = arg[iarg + 1];
    if (strcmp(key, "set") == 0) {
      set_fraction = utils::numeric(FLERR, val, false, lmp);
      if (!(set_fraction > 0.0) || !std::isfinite(set_fraction))
        error->all(FLERR, "Fix peri/timestep set must be a positive fraction of the stable time step, not {}", val);
    } else if (strcmp(key, "limit") == 0) {
      limit = utils::numeric(FLERR, val, false, lmp);
      if (!(limit > 0.0) || !std::isfinite(limit))
        error->all(FLERR, "Fix peri/timestep limit must be positive, not {}", val);
    } else if (strcmp(key, "action") == 0) {
      if (strcmp(val, "error") == 0) warn_only = false;
      else if (strcmp(val, "warn") == 0) warn_only = true;
      else error->all(FLERR, "Fix peri/timestep action must be error or warn, not '{}'", val);
    } else if (strcmp(key, "speed") == 0) {
      speed_limit = utils::numeric(FLERR, val, false, lmp);
      if (!(speed_limit > 0.0) || !std::isfinite(speed_limit))
        error->all(FLERR, "Fix peri/timestep speed must be positive, not {}", val);
    } else if (strcmp(key, "finite") == 0) {
      finite_every = utils::inumeric(FLERR, val, false, lmp);
      if (finite_every < 0) error->all(FLERR, "Fix peri/timestep finite must be >= 0, not {}", val);
    } else {
      error->all(FLERR, "Unknown fix peri/timestep keyword '{}'", key);
    }
  }
  if (set_fraction > limit)
    error->all(FLERR, "Fix peri/timestep set {} is above its own limit {}", set_fraction, limit);
  if (speed_limit > 0.0 && finite_every == 0)
    error->all(FLERR, "Fix peri/timestep speed is checked on the steps of finite N: it needs N > 0, not finite 0");
}

int FixPeriTimestep::setmask()
{
  // PRE_FORCE only to be called in setup_pre_force, where the bond families exist
  return PRE_FORCE | END_OF_STEP;
}

void FixPeriTimestep::init()
{
  pericrack::require_verlet(lmp, "Fix peri/timestep");
  lps = force->pair != nullptr && pericrack::lps_coeffs(force->pair).bulk != nullptr;
  if (force->pair == nullptr || (pericrack::pmb_coeffs(force->pair).kspring == nullptr && !lps))
    error->all(FLERR, "Fix peri/timestep requires pair_style peri/pmb (or peri/pmb/omp, "
               "peri/pmb/fast) or peri/lps (or peri/lps/omp): its bound is that of bond-based PMB or of "
               "LPS, not of {}", force->pair ? force->pair_style : "none");
  comm_forward = lps ? 1 : 0;
  pericrack::lattice_spacing(lmp, "Fix peri/timestep");
  pericrack::check_particle_volumes(lmp, groupbit, "Fix peri/timestep");
  bonds = pericrack::PeriBonds::find(lmp);
  if (!bonds.valid()) error->all(FLERR, "Fix peri/timestep found no PERI_NEIGH fix");
}

void FixPeriTimestep::setup_pre_force(int vflag)
{
  measure(vflag);
  if (set_fraction > 0.0) apply_set();
  check_limit();
}

// the state a run starts from is written at its setup: check it as well
void FixPeriTimestep::setup(int)
{
  if (finite_every > 0) check_finite();
}

// Silling-Askari's form at every atom of the group, over its intact bonds (PMB's sum, or LPS's:
// lps/lps.h); the smallest one binds.
void FixPeriTimestep::measure(int vflag)
{
  bonds.prepare(vflag, "Fix peri/timestep");
  const pericrack::PmbCoeffs pmb = pericrack::pmb_coeffs(force->pair);
  const double lc = domain->lattice->xlattice;
  const int nlocal = atom->nlocal;
  const double *vfrac = atom->vfrac, *rmass = atom->rmass;
  const int *type = atom->type, *mask = atom->mask;
  const tagint *tag = atom->tag;
  if (lps) {
    // the dilatation coupling g of every atom, then of the ghosts (their owners' values)
    const pericrack::LpsCoeffs c = pericrack::lps_coeffs(force->pair);
    coupling.assign(atom->nmax, 0.0);
    for (int i = 0; i < nlocal; i++) {
      double sum = 0.0;
      bonds.each_intact(i, [&](int, int j, double r0) {
        if (j < 0) return;
        const double lam = pericrack::pmb::horizon_scale(r0, c.cut[type[i]][type[j]], 0.5 * lc);
        sum += pericrack::lps::dilatation_term(pericrack::lps::influence(r0), r0, 1.0, vfrac[j], lam);
      });
      coupling[i] = pericrack::lps::dilatation(sum, bonds.weighted_volume(i));
    }
    pericrack::forward_comm(lmp, this);
  }

  struct {
    double dt;
    int rank;
  } mine{INF, comm->me}, all;
  tagint mine_atom = 0;
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    double k = 0.0;
    if (lps) {
      k = lps_stiffness(i);
    } else {
      bonds.each_intact(i, [&](int, int j, double r0) {
        if (j < 0) return;    // beyond this rank's ghosts: peri/pmb skips it too
        const double delta = pmb.cut[type[i]][type[j]];
        k += pericrack::pmb::bond_stiffness(pmb.kspring[type[i]][type[j]], vfrac[j], r0, delta, lc);
      });
    }
    // in atom_style peri the per-atom "mass" is the density
    // (the integrator's acceleration is ftm2v f / rho: the conversion of the host's unit style)
    const double dt = pericrack::pmb::critical_timestep(rmass[i], force->ftm2v * k);
    if (dt < mine.dt) {
      mine.dt = dt;
      mine_atom = tag[i];
    }
  }
  MPI_Allreduce(&mine, &all, 1, MPI_DOUBLE_INT, MPI_MINLOC, world);
  tagint atom_all = mine_atom;
  MPI_Bcast(&atom_all, 1, MPI_LMP_TAGINT, all.rank, world);
  if (all.dt < dt_crit) {
    dt_crit = all.dt;
    binding_atom = atom_all;
  }
  if (!std::isfinite(dt_crit))
    error->all(FLERR, "Fix peri/timestep: group {} has no intact bond, no stable time step to "
               "measure", group->names[igroup]);
  measured = true;
}

// S_i of peri/lps at local atom i (lps/lps.h): the springs of its bonds and the dilatation's
// coupling through its own and its partners' families, with the pair's moduli of i's type (the
// host takes K and G of type i for every bond of i)
double FixPeriTimestep::lps_stiffness(int i) const
{
  namespace lpsm = pericrack::lps;
  const pericrack::LpsCoeffs c = pericrack::lps_coeffs(force->pair);
  const int *type = atom->type;
  const double *vfrac = atom->vfrac;
  const double half_lc = 0.5 * domain->lattice->xlattice;
  const int ti = type[i];
  const double shear = c.shear[ti][ti], kappa = lpsm::dilatation_modulus(c.bulk[ti][ti], shear);
  const double m_i = bonds.weighted_volume(i);
  double springs = 0.0, partners = 0.0;
  bonds.each_intact(i, [&](int, int j, double r0) {
    if (j < 0) return;
    const double lam = pericrack::pmb::horizon_scale(r0, c.cut[ti][type[j]], half_lc);
    const double omega = lpsm::influence(r0), m_j = bonds.weighted_volume(j);
    springs += lpsm::spring_stiffness(shear, m_i, m_j, omega, vfrac[j], lam);
    partners += lpsm::partner_coupling(omega, r0, vfrac[j], lam, coupling[j], m_j);
  });
  return springs + kappa * (coupling[i] * coupling[i] + partners);
}

int FixPeriTimestep::pack_forward_comm(int n, int *list, double *buf, int, int *)
{
  for (int k = 0; k < n; k++) buf[k] = coupling[list[k]];
  return n;
}

void FixPeriTimestep::unpack_forward_comm(int n, int first, double *buf)
{
  for (int k = 0; k < n; k++) coupling[first + k] = buf[k];
}

void FixPeriTimestep::apply_set()
{
  const double dt = set_fraction * dt_crit;
  if (dt == update->dt) return;
  // as fix dt/reset does: keep the elapsed time, then tell everyone who caches dt
  update->update_time();
  update->dt = dt;
  update->dt_default = 0;
  if (force->pair) force->pair->reset_dt();
  for (int i = 0; i < modify->nfix; i++) modify->fix[i]->reset_dt();
  if (comm->me == 0)
    utils::logmesg(lmp, "fix peri/timestep: time step set to {:.6g} = {} x the stable {:.6g} "
                   "({}Silling-Askari, atom {})\n", dt, set_fraction, dt_crit, lps ? "state-based LPS, " : "",
                   binding_atom);
}

void FixPeriTimestep::check_limit()
{
  if (!measured || update->dt <= dt_crit) return;
  if (update->dt <= limit * dt_crit) {
    // allowed by a raised limit, but not inside the bound: say so once per run
    if (comm->me == 0)
      error->warning(FLERR, "Fix peri/timestep: timestep {:.6g} is {:.4g} x the stable time step {:.6g} "
                     "of {} (Silling-Askari), allowed by limit {}: the run may go unstable",
                     update->dt, update->dt / dt_crit, dt_crit, model(), limit);
    return;
  }
  // with set F this fix chose the step at the run's set-up: something changed it (or the bonds) since
  const std::string advice = set_fraction > 0.0
      ? fmt::format("this fix set the step at the run's set-up (set {}), so the step or the bonds changed "
                    "since (a timestep command, fix dt/reset): remove what changes it", set_fraction)
      : fmt::format("use timestep {:.6g} or less, or 'fix {} {} peri/timestep set F'", limit * dt_crit, id,
                    group->names[igroup]);
  const std::string msg = fmt::format(
      "Fix peri/timestep: timestep {:.6g} is {:.4g} x the stable time step {:.6g} of {} "
      "(Silling-Askari, atom {}), above limit {}; {}", update->dt, update->dt / dt_crit, dt_crit, model(),
      binding_atom, limit, advice);
  if (warn_only) {
    if (comm->me == 0) error->warning(FLERR, msg);
  } else {
    error->all(FLERR, msg);
  }
}

// a later timestep change (fix dt/reset, or a set of this fix) is checked too
void FixPeriTimestep::reset_dt()
{
  check_limit();
}

void FixPeriTimestep::end_of_step()
{
  if (finite_every > 0 && update->ntimestep % finite_every == 0) check_finite();
}

// At the end of a step, before its dumps and thermo output (and before the end-of-step work of
// fixes defined after this one, such as fix ave/time): the first atom with a non-finite position, velocity or force stops the run.
void FixPeriTimestep::check_finite()
{
  const int nlocal = atom->nlocal;
  const double *x = atom->x[0], *v = atom->v[0], *f = atom->f[0];
  const int *mask = atom->mask;
  // one pass over x, v and f, exact in any order (vectorised); the atom is looked for only when
  // some value is not finite
  const pericrack::StateScan scan = pericrack::scan_state(x, v, f, mask, groupbit, nlocal);
  double mine[2] = {scan.finite ? 0.0 : 1.0, scan.v2max}, all[2];
  MPI_Allreduce(mine, all, 2, MPI_DOUBLE, MPI_MAX, world);
  if (all[0] == 0.0) {
    if (speed_limit > 0.0) check_speed(all[1]);
    return;
  }

  // the first atom (lowest ID) with a non-finite position or velocity, else force
  const tagint *tag = atom->tag;
  tagint bad = std::numeric_limits<tagint>::max();
  int what = 0;
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    bool ok = true;
    for (int c = 0; c < 3; c++) ok = ok && std::isfinite(x[3 * i + c]) && std::isfinite(v[3 * i + c]);
    const bool fok = std::isfinite(f[3 * i]) && std::isfinite(f[3 * i + 1]) && std::isfinite(f[3 * i + 2]);
    if ((!ok || !fok) && tag[i] < bad) {
      bad = tag[i];
      what = ok ? 2 : 1;
    }
  }
  tagint bad_all;
  MPI_Allreduce(&bad, &bad_all, 1, MPI_LMP_TAGINT, MPI_MIN, world);
  if (bad_all == std::numeric_limits<tagint>::max()) {    // only atoms outside the group
    if (speed_limit > 0.0) check_speed(all[1]);
    return;
  }
  int what_all = bad == bad_all ? what : 0;
  int w;
  MPI_Allreduce(&what_all, &w, 1, MPI_INT, MPI_MAX, world);
  error->all(FLERR, "Fix peri/timestep: non-finite {} of atom {} at step {} (timestep {:.6g} = "
             "{:.4g} x the stable {:.6g}); stopped before it is written",
             w == 1 ? "position or velocity" : "force", bad_all, update->ntimestep, update->dt,
             update->dt / dt_crit, dt_crit);
}

// A particle far faster than anything the load can drive is the sign of an integration that has
// gone unstable while all values are still finite (positions growing without bound); v2max is
// the largest squared speed over all ranks.
void FixPeriTimestep::check_speed(double v2max)
{
  if (v2max <= speed_limit * speed_limit) return;
  error->all(FLERR, "Fix peri/timestep: a particle moves at {:.6g}, above speed {:.6g} at step {} "
             "(timestep {:.6g} = {:.4g} x the stable {:.6g}): the run has gone unstable",
             std::sqrt(v2max), speed_limit, update->ntimestep, update->dt, update->dt / dt_crit, dt_crit);
}

double FixPeriTimestep::compute_vector(int n)
{
  if (n == 0) return measured ? dt_crit : 0.0;
  if (n == 1) return measured ? update->dt / dt_crit : 0.0;
  return static_cast<double>(binding_atom);
}

void FixPeriTimestep::write_restart(FILE *fp)
{
  if (comm->me != 0) return;
  // the elapsed time too: this host's restart files keep the step, not the time
  const double now = update->atime + (update->ntimestep - update->atimestep) * update->dt;
  double list[5] = {static_cast<double>(RESTART_VERSION), dt_crit, static_cast<double>(binding_atom),
                    now, static_cast<double>(update->ntimestep)};
  int size = sizeof(list);
  fwrite(&size, sizeof(int), 1, fp);
  fwrite(list, sizeof(double), 5, fp);
}

// The limit of the intact families survives the restart: the restarted families have lost bonds.
void FixPeriTimestep::restart(char *buf)
{
  auto *list = reinterpret_cast<double *>(buf);
  if (static_cast<int>(list[0]) != RESTART_VERSION)
    error->all(FLERR, "Fix peri/timestep: unknown restart data version {}", list[0]);
  dt_crit = list[1];
  binding_atom = static_cast<tagint>(list[2]);
  measured = std::isfinite(dt_crit);
  // the elapsed time goes on from the restart file's, as in the uninterrupted run
  if (static_cast<bigint>(list[4]) == update->ntimestep) {
    update->atime = list[3];
    update->atimestep = update->ntimestep;
  }
}
