/* fix peri/energy: energy budget of a bond-based PMB run. Bonds that break are found from the
   partner lists of PERI's bond fix (through PeriBonds) at the end of the step in which the pair
   style broke them, and their energy at that step is added to the dissipated energy. */
#include "fix_peri_energy.h"

#include "lps/lps.h"
#include "pmb/pmb.h"
#include "fix_peri_impactor.h"
#include "host/fixes.h"
#include "host/peri_bonds.h"
#include "host/style_args.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "force.h"
#include "lattice.h"
#include "memory.h"
#include "modify.h"
#include "update.h"
#include "utils.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <set>

using namespace LAMMPS_NS;
using namespace FixConst;

namespace {
const int RESTART_VERSION = 1;
const int NRESTART = 9;
}    // namespace

FixPeriEnergy::FixPeriEnergy(LAMMPS *lmp, int narg, char **arg) : Fix(lmp, narg, arg)
{
  if (!atom->peri_flag || !atom->vfrac_flag || !atom->rmass_flag)
    error->all(FLERR, "Fix peri/energy requires atom_style peri");

  vector_flag = 1;
  size_vector = NVEC;
  extvector = 1;
  nevery = 1;
  restart_global = 1;
  restart_peratom = 1;
  maxexchange_dynamic = 1;    // the snapshot's width is known once the bond families exist
  maxexchange = 3;
  for (double &v : vec) v = 0.0;

  pericrack::Args args(lmp, narg, arg, "Fix peri/energy");
  int iarg = 3;
  while (iarg < narg) {
    const std::string key = arg[iarg];
    if (key != "every" && key != "impactor" && key != "peratom")
      error->all(FLERR, "Unknown fix peri/energy keyword '{}'", key);
    args.once(key);
    args.need(iarg, 1);
    if (key == "every") nevery = args.integer(iarg + 1, key, 1);
    else if (key == "impactor") impactor_id = arg[iarg + 1];
    else peratom_every = args.integer(iarg + 1, key, 1);
    iarg += 2;
  }
  if (peratom_every > 0 && peratom_every % nevery != 0)
    error->all(FLERR, "Fix peri/energy peratom {} must be a multiple of every {}", peratom_every, nevery);
  global_freq = nevery;
  if (peratom_every > 0) {
    peratom_flag = 1;
    size_peratom_cols = NOUT;
    peratom_freq = peratom_every;
  }

  grow_arrays(atom->nmax);
  atom->add_callback(Atom::GROW);
  atom->add_callback(Atom::RESTART);
  for (int i = 0; i < atom->nlocal; i++) {
    for (int k = 0; k < NOUT; k++) out[i][k] = 0.0;
    nsnap[i] = 0;
  }
}

FixPeriEnergy::~FixPeriEnergy()
{
  atom->delete_callback(id, Atom::GROW);
  atom->delete_callback(id, Atom::RESTART);
  memory->destroy(out);
  memory->destroy(snap);
  memory->destroy(nsnap);
}

int FixPeriEnergy::setmask()
{
  return END_OF_STEP;
}

void FixPeriEnergy::init()
{
  pericrack::require_verlet(lmp, "Fix peri/energy");
  const pericrack::PmbCoeffs pc = pericrack::pmb_coeffs(force->pair);
  lps = pericrack::lps_coeffs(force->pair);
  if ((pc.kspring == nullptr || pc.cut == nullptr) && lps.bulk == nullptr)
    error->all(FLERR, "Fix peri/energy requires pair_style peri/pmb, peri/pmb/omp or peri/pmb/fast, or "
                      "peri/lps or peri/lps/omp");
  kspring = pc.kspring;
  cut = pc.cut;
  half_lc = 0.5 * pericrack::lattice_spacing(lmp, "Fix peri/energy");
  bonds = pericrack::PeriBonds::find(lmp);
  if (!bonds.valid())
    error->all(FLERR, "Fix peri/energy found no PERI_NEIGH fix (the peri pair style adds it)");
  if (snap_valid && !bonds.built()) {
    if (comm->me == 0)
      error->warning(FLERR, "Fix peri/energy {}: the bond families were rebuilt (pair_style "
                            "redefined): the bonds broken so far are intact again; the dissipated "
                            "energy and the reference energy are kept", id);
    snap_valid = false;
  }

  impactor = nullptr;
  if (!impactor_id.empty()) {
    Fix *f = pericrack::find_fix(lmp, impactor_id);
    if (f == nullptr) error->all(FLERR, "Fix peri/energy impactor: fix {} does not exist", impactor_id);
    impactor = dynamic_cast<FixPeriImpactor *>(f);
    if (impactor == nullptr)
      error->all(FLERR, "Fix peri/energy impactor: fix {} is {}, not peri/impactor", impactor_id, f->style);
  }
}

void FixPeriEnergy::setup(int vflag)
{
  bonds.prepare(vflag, "Fix peri/energy");
  // the setup's force evaluation no longer has the bonds broken in the last step of the previous
  // run: their force does not act in the next half kick
  step_next = 0.0;
  ensure_width();
  take_snapshot();
  compute_energies(peratom_flag != 0);
  if (!ref_set) {
    ref_set = true;
    body_ref = vec[KE] + vec[STRAIN] + vec[DISSIPATED] + vec[BREAK_STEP];
    e_ref = vec[TOTAL];
    vec[BODY_WORK] = 0.0;
    vec[RESIDUAL] = 0.0;
    vec[E_REF] = e_ref;
    if (comm->me == 0)
      utils::logmesg(lmp, "fix peri/energy: reference energy {:.10g} (body {:.10g}, impactor {:.10g}, "
                          "contact {:.10g})\n", e_ref, body_ref, vec[IMP_KE], vec[CONTACT_E]);
  }
}

void FixPeriEnergy::end_of_step()
{
  detect_broken();
  if (peratom_every > 0 && update->ntimestep % peratom_every == 0) compute_energies(true);
}

// The snapshot holds, per atom, the sorted IDs of its intact partners, in as many columns as
// PERI's partner rows have (fixed once the families are built or read from a restart).
void FixPeriEnergy::ensure_width()
{
  const int w = std::max(1, bonds.max_row());
  if (snap != nullptr && w <= width) return;
  memory->destroy(snap);
  width = w;
  memory->create(snap, std::max(1, atom->nmax), width, "peri/energy:snap");
  maxexchange = 3 + width;
  snap_valid = false;
}

void FixPeriEnergy::take_snapshot()
{
  const int nlocal = atom->nlocal;
  const pericrack::BondRows rows = bonds.rows();
  double removed = 0.0;
  for (int i = 0; i < nlocal; i++) {
    tagint *s = snap[i];
    int n = 0;
    for (int jj = 0; jj < rows.size(i); jj++)
      if (rows.intact(i, jj)) s[n++] = rows.tag(i, jj);
    std::sort(s, s + n);
    if (snap_valid && n < nsnap[i] && (atom->mask[i] & groupbit)) removed += 0.5 * (nsnap[i] - n);
    nsnap[i] = n;
  }
  if (snap_valid) {
    double all = 0.0;
    MPI_Allreduce(&removed, &all, 1, MPI_DOUBLE, MPI_SUM, world);
    if (all > 0.0 && comm->me == 0)
      utils::logmesg(lmp, "fix peri/energy: {:.1f} bonds were cut or broken between runs (in a new "
                          "fix's cuts or the setup's force evaluation): their energy is not counted "
                          "as dissipated (it shows in the residual)\n", all);
  }
  snap_valid = true;
}

// Energy density at i of the half-bond i->j with reference length r0, at the current positions,
// exactly as peri/pmb sees it (its minimum-image convention included); with fdens, also the
// bond's force density on i (peri/pmb's delx * fbond).
double FixPeriEnergy::half_bond_density(int i, int j, double r0, double *fdens) const
{
  double **x = atom->x;
  double delx = x[i][0] - x[j][0], dely = x[i][1] - x[j][1], delz = x[i][2] - x[j][2];
  if (domain->xperiodic || domain->yperiodic || domain->zperiodic) pericrack::minimum_image(domain, delx, dely, delz);
  const int it = atom->type[i], jt = atom->type[j];
  const pericrack::pmb::Bond b = pericrack::pmb::bond(delx * delx + dely * dely + delz * delz, r0, kspring[it][jt],
                                                      atom->vfrac[j], cut[it][jt], half_lc);
  if (fdens) {
    fdens[0] = delx * b.fbond;
    fdens[1] = dely * b.fbond;
    fdens[2] = delz * b.fbond;
  }
  return pericrack::pmb::half_bond_energy(b.rk, b.dr);
}

FixPeriEnergy::LpsBond FixPeriEnergy::lps_bond(int i, int j, double r0) const
{
  double **x = atom->x;
  double d[3] = {x[i][0] - x[j][0], x[i][1] - x[j][1], x[i][2] - x[j][2]};
  if (domain->xperiodic || domain->yperiodic || domain->zperiodic) pericrack::minimum_image(domain, d[0], d[1], d[2]);
  const double r = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
  const double lam = pericrack::pmb::horizon_scale(r0, lps.cut[atom->type[i]][atom->type[j]], half_lc);
  return {pericrack::lps::influence(r0), pericrack::pmb::extension(r, r0), atom->vfrac[j] * lam};
}

double FixPeriEnergy::lps_dilatation(int i) const
{
  double sum = 0.0;
  bonds.each_intact(i, [&](int, int j, double r0) {
    if (j < 0) return;
    const LpsBond b = lps_bond(i, j, r0);
    sum += pericrack::lps::dilatation_term(b.omega, r0, b.e, b.vlam, 1.0);
  });
  return pericrack::lps::dilatation(sum, bonds.weighted_volume(i));
}

// W_i with the moduli of i's type, as peri/lps takes them
double FixPeriEnergy::lps_density(int i) const
{
  const int t = atom->type[i];
  const double theta = lps_dilatation(i);
  double w = pericrack::lps::volumetric_energy(lps.bulk[t][t], theta);
  bonds.each_intact(i, [&](int, int j, double r0) {
    if (j >= 0) w += lps_bond_density(i, j, r0, theta);
  });
  return w;
}

double FixPeriEnergy::lps_bond_density(int i, int j, double r0, double theta) const
{
  const int t = atom->type[i];
  const LpsBond b = lps_bond(i, j, r0);
  const double ed = pericrack::lps::deviatoric_extension(b.e, theta, r0);
  return pericrack::lps::deviatoric_energy_term(lps.shear[t][t], bonds.weighted_volume(i), b.omega, ed, b.vlam, 1.0);
}

// Bonds only go from intact to broken, so an atom with as many intact partners as in its
// snapshot has lost none: only the atoms whose count dropped are compared with the snapshot.
void FixPeriEnergy::detect_broken()
{
  if (!snap_valid) return;
  const int nlocal = atom->nlocal;
  const pericrack::BondRows rows = bonds.rows();
  double **x0 = atom->x0;
  const double *vfrac = atom->vfrac, *rmass = atom->rmass;
  double **v = atom->v, **f = atom->f;
  const int *mask = atom->mask;
  const bool periodic = domain->xperiodic || domain->yperiodic || domain->zperiodic;
  // the step's drift of a particle under velocity Verlet (fix nve): x(n+1) - x(n)
  const double dt = update->dt, dtf = 0.5 * update->dt * force->ftm2v;
  const bool exact_step = nevery == 1;
  // the drift of the step just done carried the force of the bonds broken in the step before
  step_pending += step_next;
  step_next = 0.0;
  for (int i = 0; i < nlocal; i++) {
    const int n = rows.intact_count(i);
    if (n == nsnap[i]) continue;
    scratch.clear();
    for (int jj = 0; jj < rows.size(i); jj++)
      if (rows.intact(i, jj)) scratch.push_back(rows.tag(i, jj));
    std::sort(scratch.begin(), scratch.end());
    if (n < nsnap[i]) {
      const bool in_group = (mask[i] & groupbit) != 0;
      double theta_i = NAN;    // LPS: i's dilatation now, over its intact bonds
      size_t k = 0;
      for (int m = 0; m < nsnap[i]; m++) {
        const tagint t = snap[i][m];
        while (k < scratch.size() && scratch[k] < t) k++;
        if (k < scratch.size() && scratch[k] == t) continue;    // still intact
        const int j = atom->map(t);
        if (j < 0) {    // the pair drops a partner it no longer sees, without an energy
          if (in_group) lost_pending += 0.5;
          continue;
        }
        // r0 of the bond: its reference length from the reference positions, as PERI built it
        double d[3] = {x0[i][0] - x0[j][0], x0[i][1] - x0[j][1], x0[i][2] - x0[j][2]};
        if (periodic) pericrack::minimum_image(domain, d[0], d[1], d[2]);
        const double r0 = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        double fb[3] = {0.0, 0.0, 0.0};
        if (lps.bulk != nullptr && std::isnan(theta_i)) theta_i = lps_dilatation(i);
        const double e = lps.bulk != nullptr ? lps_bond_density(i, j, r0, theta_i) : half_bond_density(i, j, r0, fb);
        out[i][DISS_D] += e;
        if (in_group) {
          diss_pending += e * vfrac[i];
          broken_pending += 0.5;
          if (exact_step && lps.bulk == nullptr) {
            // the half-bond's force of this step still acts in the next half kick: its work over
            // the next drift (trapezoid rule of velocity Verlet) is lost from the kinetic energy
            double w = 0.0;
            for (int a = 0; a < 3; a++) w += fb[a] * dt * (v[i][a] + dtf * f[i][a] / rmass[i]);
            step_next -= 0.5 * w * vfrac[i];
          }
        }
      }
    }
    // n > nsnap[i] only when the families were rebuilt: start again from them
    std::copy(scratch.begin(), scratch.end(), snap[i]);
    nsnap[i] = n;
  }
}

// Sums this rank's pending dissipation into the totals every rank holds, and n more values of the
// caller's over all ranks, in one reduction (collective).
void FixPeriEnergy::commit(double *more, int n)
{
  double loc[4 + NMORE] = {diss_pending, broken_pending, lost_pending, step_pending}, all[4 + NMORE];
  for (int k = 0; k < n; k++) loc[4 + k] = more[k];
  MPI_Allreduce(loc, all, 4 + n, MPI_DOUBLE, MPI_SUM, world);
  diss_all += all[0];
  broken_all += all[1];
  lost_all += all[2];
  step_all += all[3];
  diss_pending = broken_pending = lost_pending = step_pending = 0.0;
  for (int k = 0; k < n; k++) more[k] = all[4 + k];
}

// Kinetic and strain energy of the group now, and the derived budget (collective). Each local
// end of a bond adds its half, so bonds to ghosts are counted once over all ranks.
void FixPeriEnergy::compute_energies(bool peratom)
{
  const int nlocal = atom->nlocal;
  double **v = atom->v;
  const double *rmass = atom->rmass, *vfrac = atom->vfrac;
  const int *mask = atom->mask;
  double ke = 0.0, strain = 0.0;
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) {
      if (peratom) out[i][STRAIN_D] = 0.0;
      continue;
    }
    ke += force->mvv2e * (0.5 * rmass[i] * vfrac[i] * (v[i][0] * v[i][0] + v[i][1] * v[i][1] + v[i][2] * v[i][2]));
    double w = 0.0;
    if (lps.bulk != nullptr)
      w = lps_density(i);
    else
      bonds.each_intact(i, [&](int, int j, double r0) {
        if (j >= 0) w += half_bond_density(i, j, r0);
      });
    strain += w * vfrac[i];
    if (peratom) out[i][STRAIN_D] = w;
  }
  double sums[NMORE] = {ke, strain};
  commit(sums, NMORE);

  vec[KE] = sums[0];
  vec[STRAIN] = sums[1];
  vec[DISSIPATED] = diss_all;
  vec[IMP_KE] = impactor ? impactor->kinetic_energy() : 0.0;
  vec[CONTACT_E] = impactor ? impactor->contact_energy() : 0.0;
  vec[BREAK_STEP] = step_all;
  vec[TOTAL] = vec[KE] + vec[STRAIN] + vec[DISSIPATED] + vec[BREAK_STEP] + vec[IMP_KE] + vec[CONTACT_E];
  vec[BODY_WORK] = vec[KE] + vec[STRAIN] + vec[DISSIPATED] + vec[BREAK_STEP] - body_ref;
  vec[RESIDUAL] = vec[TOTAL] - e_ref;
  vec[NBROKEN] = broken_all;
  vec[E_REF] = e_ref;
  vec[NLOST] = lost_all;
  stamp = update->ntimestep;
}

// Evaluated on demand (thermo, variables and fix ave/time ask on every rank): the strain energy
// is a loop over all bonds, paid only on the steps that print it.
double FixPeriEnergy::compute_vector(int n)
{
  if (!ref_set || !snap_valid) return 0.0;
  if (stamp != update->ntimestep) compute_energies(false);
  return vec[n];
}

void FixPeriEnergy::write_restart(FILE *fp)
{
  commit();    // every rank writes fix info: the pending sums can be reduced here
  if (comm->me != 0) return;
  double list[NRESTART] = {static_cast<double>(RESTART_VERSION), ref_set ? 1.0 : 0.0, e_ref, body_ref,
                           diss_all, broken_all, lost_all, static_cast<double>(nevery), step_all};
  int size = sizeof(list);
  fwrite(&size, sizeof(int), 1, fp);
  fwrite(list, sizeof(double), NRESTART, fp);
}

void FixPeriEnergy::restart(char *buf)
{
  auto *list = reinterpret_cast<double *>(buf);
  if (static_cast<int>(list[0]) != RESTART_VERSION)
    error->all(FLERR, "Fix peri/energy: restart data of another version ({})", list[0]);
  ref_set = list[1] != 0.0;
  e_ref = list[2];
  body_ref = list[3];
  diss_all = list[4];
  broken_all = list[5];
  lost_all = list[6];
  step_all = list[8];
  diss_pending = broken_pending = lost_pending = step_pending = 0.0;
}

double FixPeriEnergy::memory_usage()
{
  return static_cast<double>(atom->nmax) * (NOUT * sizeof(double) + sizeof(int) + width * sizeof(tagint));
}

void FixPeriEnergy::grow_arrays(int nmax)
{
  memory->grow(out, nmax, NOUT, "peri/energy:out");
  memory->grow(nsnap, nmax, "peri/energy:nsnap");
  if (snap != nullptr) memory->grow(snap, nmax, width, "peri/energy:snap");
  array_atom = out;
}

void FixPeriEnergy::copy_arrays(int i, int j, int)
{
  for (int k = 0; k < NOUT; k++) out[j][k] = out[i][k];
  nsnap[j] = nsnap[i];
  if (snap != nullptr) std::copy(snap[i], snap[i] + nsnap[i], snap[j]);
}

int FixPeriEnergy::pack_exchange(int i, double *buf)
{
  buf[0] = out[i][STRAIN_D];
  buf[1] = out[i][DISS_D];
  const int n = snap != nullptr ? nsnap[i] : 0;
  buf[2] = n;
  for (int m = 0; m < n; m++) buf[3 + m] = ubuf(snap[i][m]).d;
  return 3 + n;
}

int FixPeriEnergy::unpack_exchange(int nlocal, double *buf)
{
  out[nlocal][STRAIN_D] = buf[0];
  out[nlocal][DISS_D] = buf[1];
  const int n = static_cast<int>(buf[2]);
  if (snap != nullptr && n <= width) {
    nsnap[nlocal] = n;
    for (int m = 0; m < n; m++) snap[nlocal][m] = static_cast<tagint>(ubuf(buf[3 + m]).i);
  } else {
    nsnap[nlocal] = 0;
  }
  return 3 + n;
}

// per atom in restart files: the dissipated energy density (the snapshot is taken again at setup
// from the partner lists, which PERI's fix restores)
int FixPeriEnergy::pack_restart(int i, double *buf)
{
  buf[0] = 2;    // LAMMPS convention: count of values including this one
  buf[1] = out[i][DISS_D];
  return 2;
}

void FixPeriEnergy::unpack_restart(int nlocal, int nth)
{
  double **extra = atom->extra;
  int m = 0;
  for (int i = 0; i < nth; i++) m += static_cast<int>(extra[nlocal][m]);
  out[nlocal][DISS_D] = extra[nlocal][m + 1];
  out[nlocal][STRAIN_D] = 0.0;
  nsnap[nlocal] = 0;
}
