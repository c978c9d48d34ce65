/* fix peri/impactor: a rigid cylinder with its own position and velocity, pushed back by the
   peridynamic particles it touches (Newton's third law). Geometry lives in geometry/cylinder.

   Time stepping next to fix nve (velocity Verlet of the particles):
   - kinematic: the impactor drifts in initial_integrate; in post_integrate (positions at n+1,
     particle velocities at n+1/2) particles inside are put on the surface and their approaching
     normal velocity is replaced by the impactor's. The impactor's new velocity and the particle
     velocities are solved together (a perfectly inelastic, frictionless impulse), so the impulse
     given to the particles is exactly the impulse taken from the impactor.
   - penalty: post_force adds the contact force density to f; the impactor gets the opposite
     total force in its own half kicks (initial_integrate / final_integrate), i.e. the same
     velocity Verlet as the particles with the same forces at the same instants. */
#include "fix_peri_impactor.h"
#include "host/peri_bonds.h"
#include "host/style_args.h"
#include "host/style_units.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "force.h"
#include "group.h"
#include "lattice.h"
#include "memory.h"
#include "neighbor.h"
#include "update.h"
#include "utils.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>

using namespace LAMMPS_NS;
using namespace FixConst;
using pericrack::Vec3;

namespace {
const int RESTART_VERSION = 1;
const int RESTART_SIZE = 17;
const double DT_SAFETY = 0.5;    // fraction of the penalty's own stability limit that dt may use
// the impactor's travel per step, in particle spacings: above STEP_WARN a warning, above
// STEP_ERROR an error (measured: the momentum given to a block falls short by 0.6 % at 0.1,
// 4 % at 0.25, 9 % at 0.5, 55 % at 1 and 78 % at 1.5 spacings per step; docs/reference/fix_peri_impactor.md)
const double STEP_WARN = 0.1;
const double STEP_ERROR = 0.5;
}    // namespace

FixPeriImpactor::FixPeriImpactor(LAMMPS *lmp, int narg, char **arg) : Fix(lmp, narg, arg)
{
  if (!atom->rmass_flag || !atom->vfrac_flag)
    error->all(FLERR, "Fix peri/impactor requires an atom style with rmass and vfrac (atom_style peri)");
  if (narg < 4) error->all(FLERR, "Illegal fix peri/impactor command: geometry keyword missing");
  if (strcmp(arg[3], "cylinder") != 0)
    error->all(FLERR, "Fix peri/impactor supports the geometry cylinder only, not '{}'", arg[3]);

  vector_flag = 1;
  size_vector = 15;
  global_freq = 1;
  extvector = 0;
  restart_global = 1;
  peratom_flag = 1;
  size_peratom_cols = 3;
  peratom_freq = 1;
  time_integrate = 0;    // it integrates its own body only; the particles need fix nve

  double scale[3];
  pericrack::units_scale(lmp, narg, arg, 4, "Fix peri/impactor", scale,
                         {"center", "radius", "length", "velocity"});

  pericrack::Args args(lmp, narg, arg, "Fix peri/impactor");

  int axis = -1;
  double center[3] = {0, 0, 0}, radius = 0.0, length = 0.0;
  bool have_axis = false, have_center = false, have_radius = false, have_length = false;
  bool have_mass = false, have_velocity = false;
  mass = 0.0;
  vel[0] = vel[1] = vel[2] = 0.0;

  int iarg = 4;
  // a number of the keyword at arg[iarg]; 1e400 reads as inf: every number must be finite
  auto num = [&](int k) { return args.number(k, arg[iarg]); };
  while (iarg < narg) {
    const std::string key = arg[iarg];
    args.once(key);
    if (key == "axis") {
      args.need(iarg, 1);
      const std::string a = arg[iarg + 1];
      if (a == "x") axis = 0;
      else if (a == "y") axis = 1;
      else if (a == "z") axis = 2;
      else error->all(FLERR, "Fix peri/impactor axis must be x, y or z, not '{}'", a);
      have_axis = true;
      iarg += 2;
    } else if (key == "center") {
      args.need(iarg, 3);
      for (int k = 0; k < 3; k++) center[k] = num(iarg + 1 + k);
      have_center = true;
      iarg += 4;
    } else if (key == "radius") {
      args.need(iarg, 1);
      radius = num(iarg + 1);
      if (!(radius > 0.0)) error->all(FLERR, "Fix peri/impactor radius must be positive, not {}", radius);
      have_radius = true;
      iarg += 2;
    } else if (key == "length") {
      args.need(iarg, 1);
      length = num(iarg + 1);
      if (!(length > 0.0)) error->all(FLERR, "Fix peri/impactor length must be positive, not {}", length);
      have_length = true;
      iarg += 2;
    } else if (key == "mass") {
      args.need(iarg, 1);
      mass = num(iarg + 1);
      if (!(mass > 0.0)) error->all(FLERR, "Fix peri/impactor mass must be positive, not {}", mass);
      have_mass = true;
      iarg += 2;
    } else if (key == "velocity") {
      args.need(iarg, 3);
      for (int k = 0; k < 3; k++) vel[k] = num(iarg + 1 + k);
      have_velocity = true;
      iarg += 4;
    } else if (key == "contact") {
      args.need(iarg, 1);
      const std::string mode = arg[iarg + 1];
      if (mode == "kinematic") {
        penalty = false;
        iarg += 2;
      } else if (mode == "penalty") {
        args.need(iarg, 2);
        kpenalty = num(iarg + 2);
        if (!(kpenalty > 0.0))
          error->all(FLERR, "Fix peri/impactor contact penalty K must be positive, not {}", kpenalty);
        penalty = true;
        iarg += 3;
      } else {
        error->all(FLERR, "Fix peri/impactor contact must be kinematic or penalty, not '{}'", mode);
      }
    } else if (key == "units") {
      args.need(iarg, 1);
      iarg += 2;    // handled above
    } else {
      error->all(FLERR, "Unknown fix peri/impactor keyword '{}'", key);
    }
  }
  std::string missing;
  if (!have_axis) missing += " axis";
  if (!have_center) missing += " center";
  if (!have_radius) missing += " radius";
  if (!have_length) missing += " length";
  if (!have_mass) missing += " mass";
  if (!have_velocity) missing += " velocity";
  if (!missing.empty()) error->all(FLERR, "Fix peri/impactor cylinder is missing keyword(s):{}", missing);

  // lengths and velocities follow the lattice of their direction; the radius that of the first
  // transverse direction (equal on the cubic lattices of peridynamic bodies)
  for (int k = 0; k < 3; k++) {
    center[k] *= scale[k];
    vel[k] *= scale[k];
  }
  const std::string err = pericrack::make_cylinder(axis, Vec3(center[0], center[1], center[2]),
      radius * scale[(axis + 1) % 3], length * scale[axis], cyl);
  if (!err.empty()) error->all(FLERR, "Fix peri/impactor cylinder: {}", err);

  grow_arrays(atom->nmax);
  atom->add_callback(Atom::GROW);
  clear_fatom();
}

FixPeriImpactor::~FixPeriImpactor()
{
  atom->delete_callback(id, Atom::GROW);
  memory->destroy(fatom);
}

int FixPeriImpactor::setmask()
{
  int mask = INITIAL_INTEGRATE;
  if (penalty) mask |= POST_FORCE | FINAL_INTEGRATE;
  else mask |= POST_INTEGRATE;
  return mask;
}

void FixPeriImpactor::init()
{
  pericrack::require_verlet(lmp, "Fix peri/impactor");
  if (group->count(igroup) == 0)
    error->all(FLERR, "Fix peri/impactor group {} has no atoms", group->names[igroup]);
  // the particle spacing: cube root of the smallest particle volume of the group
  const double vmin = pericrack::check_particle_volumes(lmp, groupbit, "Fix peri/impactor");
  spacing = vmin > 0.0 ? std::cbrt(vmin) : 0.0;
  reset_dt();
}

// An impactor that moves a large part of a particle spacing per step skips layers of particles
// (they end up deep inside it, even nearer its far side): it tunnels and transfers too little
// momentum. Checked at every run's init and whenever dt changes, with the current velocity.
void FixPeriImpactor::check_step_length()
{
  if (!(spacing > 0.0)) return;
  const double speed = std::hypot(std::hypot(vel[0], vel[1]), vel[2]);
  if (!std::isfinite(speed)) check_finite("time step check");
  // the smallest length the step must resolve: the particle spacing, or a thinner impactor
  // (a disc thinner than its step passes through the body without a contact)
  const double size = std::min(spacing, std::min(cyl.r, 2.0 * cyl.h));
  const double per_step = speed * update->dt / size;
  if (!(per_step > STEP_WARN)) return;
  const std::string what = size == spacing
      ? fmt::format("Fix peri/impactor: the impactor moves {:.3g} particle spacings per step (speed {:.6g} x "
                    "timestep {:.6g}; spacing {:.6g}, the cube root of the smallest particle volume of group {})",
                    per_step, speed, update->dt, spacing, group->names[igroup])
      : fmt::format("Fix peri/impactor: the impactor moves {:.3g} times its {} per step (speed {:.6g} x "
                    "timestep {:.6g}; {} {:.6g}, below the particle spacing {:.6g})",
                    per_step, size == cyl.r ? "radius" : "length", speed, update->dt,
                    size == cyl.r ? "radius" : "length", size, spacing);
  if (per_step > STEP_ERROR)
    error->all(FLERR, "{}: above {} it tunnels through layers of particles and gives the body far "
               "too little momentum; use timestep {:.6g} or less", what, STEP_ERROR,
               STEP_WARN * size / speed);
  if (comm->me == 0)
    error->warning(FLERR, "{}: above {} the momentum it gives the body falls short (about 1 % at "
                   "0.1, 9 % at 0.5); timestep {:.6g} or less avoids that", what, STEP_WARN,
                   STEP_WARN * size / speed);
}

void FixPeriImpactor::reset_dt()
{
  dtv = update->dt;
  dtf = 0.5 * update->dt * force->ftm2v;
  check_step_length();
  // checked again whenever the time step changes (fix peri/timestep set, fix dt/reset)
  if (penalty) {
    // A particle pressed into the surface is a spring K*vfrac on a mass rmass*vfrac, coupled to
    // the impactor: omega^2 = K (1/rmass + vfrac/M). Leapfrog is stable for dt < 2/omega.
    double loc[2] = {-1e300, 0.0}, all[2];    // -min density, max volume
    for (int i = 0; i < atom->nlocal; i++)
      if (atom->mask[i] & groupbit) {
        loc[0] = std::max(loc[0], -atom->rmass[i]);
        loc[1] = std::max(loc[1], atom->vfrac[i]);
      }
    MPI_Allreduce(loc, all, 2, MPI_DOUBLE, MPI_MAX, world);
    const double rho_min = -all[0], vmax = all[1];
    if (!(rho_min > 0.0))
      error->all(FLERR, "Fix peri/impactor needs a positive density (set density) in group {}",
                 group->names[igroup]);
    const double omega2 = kpenalty * force->ftm2v * (1.0 / rho_min + vmax / mass);
    const double dt_stable = 2.0 / std::sqrt(omega2);
    if (update->dt > DT_SAFETY * dt_stable)
      error->all(FLERR, "Fix peri/impactor: timestep {:.6g} too large for contact penalty K = {:.6g}: "
                 "the contact alone is stable below {:.6g}, allowed is {} of that, i.e. {:.6g}",
                 update->dt, kpenalty, dt_stable, DT_SAFETY, DT_SAFETY * dt_stable);
  }
}

void FixPeriImpactor::setup(int)
{
  if (!overlap_checked) check_overlap();
  // penalty: the force of the setup's positions feeds the first half kick, as fix nve's does
  // (kinematic: the per-atom forces of the last step stay, e.g. for a dump after a run 0)
  if (penalty) contact_penalty();
  check_finite("setup");
}

void FixPeriImpactor::initial_integrate(int)
{
  if (penalty)
    for (int k = 0; k < 3; k++) {
      vel[k] += dtf * fcontact[k] / mass;
      impulse[k] += 0.5 * dtv * fcontact[k];
    }
  cyl.c = cyl.c + dtv * Vec3(vel[0], vel[1], vel[2]);
}

void FixPeriImpactor::post_integrate()
{
  contact_kinematic();
  check_finite("kinematic contact");
}

void FixPeriImpactor::post_force(int)
{
  contact_penalty();
}

void FixPeriImpactor::final_integrate()
{
  for (int k = 0; k < 3; k++) {
    vel[k] += dtf * fcontact[k] / mass;
    impulse[k] += 0.5 * dtv * fcontact[k];
  }
  check_finite("penalty contact");
}

// The nearest surface point of a particle at offset d from the impactor's centre (out of line:
// only particles inside the bounding box get here).
__attribute__((noinline)) pericrack::SurfaceHit FixPeriImpactor::hit_near(const double *d) const
{
  return pericrack::nearest_surface_rel(cyl, Vec3(d[0], d[1], d[2]));
}

FixPeriImpactor::Box FixPeriImpactor::box() const
{
  Box b;
  b.cx = cyl.c.x, b.cy = cyl.c.y, b.cz = cyl.c.z;
  double e[3] = {cyl.r, cyl.r, cyl.r};
  e[cyl.axis] = cyl.h;
  b.ex = e[0], b.ey = e[1], b.ez = e[2];
  b.periodic = domain->xperiodic || domain->yperiodic || domain->zperiodic;
  return b;
}

// Nearest surface point of a particle relative to the impactor. The cheap per-axis rejection
// (outside the bounding box) comes first, inline in the loops over the particles: far from the
// impactor this is all the fix costs.
inline pericrack::SurfaceHit FixPeriImpactor::hit(const Box &b, const double *x) const
{
  double d[3] = {x[0] - b.cx, x[1] - b.cy, x[2] - b.cz};
  if (b.periodic) pericrack::minimum_image(domain, d[0], d[1], d[2]);
  if (!(std::fabs(d[0]) < b.ex) || !(std::fabs(d[1]) < b.ey) || !(std::fabs(d[2]) < b.ez))
    return pericrack::SurfaceHit();
  return hit_near(d);
}

void FixPeriImpactor::contact_kinematic()
{
  double **x = atom->x, **v = atom->v;
  double *rmass = atom->rmass, *vfrac = atom->vfrac;
  int *mask = atom->mask;
  const int nlocal = atom->nlocal;

  // fatom is zero but at the atoms touched at the last call, which still have those indices
  // unless atoms were exchanged or sorted since (a neighbour build); else the whole array
  if (touched_step_ < 0 || neighbor->lastcall >= touched_step_) clear_fatom();
  else
    for (const int i : touched) fatom[i][0] = fatom[i][1] = fatom[i][2] = 0.0;
  touched_step_ = update->ntimestep;
  touched.clear();
  normals.clear();
  // sums over approaching particles: A = sum m n n^T (xx yy zz xy xz yz), b = sum m n (n.v), count
  double loc[10] = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0}, all[10];
  const Box b = box();
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    const pericrack::SurfaceHit s = hit(b, x[i]);
    if (!(s.depth > 0.0)) continue;
    loc[9] += 1.0;
    const double n[3] = {s.normal.x, s.normal.y, s.normal.z};
    // back onto the surface along the normal (no image flags or wrapping involved)
    for (int k = 0; k < 3; k++) x[i][k] += s.depth * n[k];
    const double un = (v[i][0] - vel[0]) * n[0] + (v[i][1] - vel[1]) * n[1] + (v[i][2] - vel[2]) * n[2];
    if (!(un < 0.0)) continue;    // already separating: only its position is corrected
    const double m = rmass[i] * vfrac[i];
    const double vn = v[i][0] * n[0] + v[i][1] * n[1] + v[i][2] * n[2];
    loc[0] += m * n[0] * n[0];
    loc[1] += m * n[1] * n[1];
    loc[2] += m * n[2] * n[2];
    loc[3] += m * n[0] * n[1];
    loc[4] += m * n[0] * n[2];
    loc[5] += m * n[1] * n[2];
    for (int k = 0; k < 3; k++) loc[6 + k] += m * n[k] * vn;
    touched.push_back(i);
    normals.insert(normals.end(), n, n + 3);
  }
  MPI_Allreduce(loc, all, 10, MPI_DOUBLE, MPI_SUM, world);
  ncontact = all[9];
  epenalty = 0.0;

  // (M I + A) V' = M V + b: the impactor's velocity after the inelastic normal impulse
  const double a00 = mass + all[0], a11 = mass + all[1], a22 = mass + all[2];
  const double a01 = all[3], a02 = all[4], a12 = all[5];
  const double r[3] = {mass * vel[0] + all[6], mass * vel[1] + all[7], mass * vel[2] + all[8]};
  const double c00 = a11 * a22 - a12 * a12, c01 = a02 * a12 - a01 * a22, c02 = a01 * a12 - a02 * a11;
  const double c11 = a00 * a22 - a02 * a02, c12 = a01 * a02 - a00 * a12, c22 = a00 * a11 - a01 * a01;
  const double det = a00 * c00 + a01 * c01 + a02 * c02;    // > 0: M I + (positive semi-definite)
  double vnew[3] = {vel[0], vel[1], vel[2]};
  if (all[0] + all[1] + all[2] > 0.0) {
    vnew[0] = (c00 * r[0] + c01 * r[1] + c02 * r[2]) / det;
    vnew[1] = (c01 * r[0] + c11 * r[1] + c12 * r[2]) / det;
    vnew[2] = (c02 * r[0] + c12 * r[1] + c22 * r[2]) / det;
  }
  for (int k = 0; k < 3; k++) {
    const double j = mass * (vnew[k] - vel[k]) / force->ftm2v;    // impulse on the impactor
    impulse[k] += j;
    fcontact[k] = j / dtv;
    vel[k] = vnew[k];
  }
  for (size_t t = 0; t < touched.size(); t++) {
    const int i = touched[t];
    const double *n = &normals[3 * t];
    const double un = (v[i][0] - vel[0]) * n[0] + (v[i][1] - vel[1]) * n[1] + (v[i][2] - vel[2]) * n[2];
    const double m = rmass[i] * vfrac[i];
    for (int k = 0; k < 3; k++) {
      v[i][k] -= un * n[k];
      fatom[i][k] = -m * un * n[k] / (force->ftm2v * dtv);    // its impulse over the step
    }
  }
}

void FixPeriImpactor::contact_penalty()
{
  double **x = atom->x, **f = atom->f;
  double *vfrac = atom->vfrac;
  int *mask = atom->mask;
  const int nlocal = atom->nlocal;

  // force density K*depth along the outward normal; energy 1/2 K depth^2 per unit volume
  double loc[5] = {0, 0, 0, 0, 0}, all[5];
  clear_fatom();
  const Box b = box();
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    const pericrack::SurfaceHit s = hit(b, x[i]);
    if (!(s.depth > 0.0)) continue;
    const double fd = kpenalty * s.depth;
    const double n[3] = {s.normal.x, s.normal.y, s.normal.z};
    for (int k = 0; k < 3; k++) {
      f[i][k] += fd * n[k];    // a force density: per unit volume, as PERI's forces
      fatom[i][k] = fd * n[k] * vfrac[i];
      loc[k] -= fatom[i][k];
    }
    loc[3] += 0.5 * fd * s.depth * vfrac[i];
    loc[4] += 1.0;
  }
  MPI_Allreduce(loc, all, 5, MPI_DOUBLE, MPI_SUM, world);
  for (int k = 0; k < 3; k++) fcontact[k] = all[k];
  epenalty = all[3];
  ncontact = all[4];
}

void FixPeriImpactor::check_finite(const char *where) const
{
  const Vec3 v(vel[0], vel[1], vel[2]), f(fcontact[0], fcontact[1], fcontact[2]);
  if (!pericrack::finite(cyl.c) || !pericrack::finite(v) || !pericrack::finite(f) ||
      !std::isfinite(epenalty))
    error->all(FLERR, "Fix peri/impactor: non-finite impactor position, velocity or contact force "
               "at step {} ({})", update->ntimestep, where);
}

void FixPeriImpactor::check_overlap()
{
  double loc = 0.0, all = 0.0;
  const Box b = box();
  for (int i = 0; i < atom->nlocal; i++)
    if (atom->mask[i] & groupbit) loc = std::max(loc, hit(b, atom->x[i]).depth);
  MPI_Allreduce(&loc, &all, 1, MPI_DOUBLE, MPI_MAX, world);
  const double spacing = pericrack::lattice_problem(lmp).empty() ? domain->lattice->xlattice : 0.0;
  // any real overlap: the first contact step pushes those particles out at once (a shock no
  // experiment has); a lattice that does not fit the body's size is the usual cause
  if (comm->me == 0 && spacing > 0.0 && all > 1e-6 * spacing)
    error->warning(FLERR, "Fix peri/impactor: the impactor starts overlapping the body by {:.6g} "
                   "({:.3g} lattice spacing(s)): the first step pushes those particles out", all,
                   all / spacing);
  overlap_checked = true;
}

double FixPeriImpactor::compute_vector(int n)
{
  if (n < 3) return cyl.c[n];
  if (n < 6) return vel[n - 3];
  if (n < 9) return fcontact[n - 6];
  if (n == 9) return ncontact;
  if (n == 10) return kinetic_energy();
  if (n < 14) return impulse[n - 11];
  return contact_energy();
}

double FixPeriImpactor::kinetic_energy() const
{
  return 0.5 * force->mvv2e * mass * (vel[0] * vel[0] + vel[1] * vel[1] + vel[2] * vel[2]);
}

void FixPeriImpactor::write_restart(FILE *fp)
{
  if (comm->me != 0) return;
  double list[RESTART_SIZE] = {static_cast<double>(RESTART_VERSION),
                               cyl.c.x, cyl.c.y, cyl.c.z, vel[0], vel[1], vel[2],
                               fcontact[0], fcontact[1], fcontact[2],
                               impulse[0], impulse[1], impulse[2],
                               ncontact, epenalty, mass, penalty ? 1.0 : 0.0};
  int size = sizeof(list);
  fwrite(&size, sizeof(int), 1, fp);
  fwrite(list, sizeof(double), RESTART_SIZE, fp);
}

// The restart's position and velocity replace those of the command: the impactor continues.
void FixPeriImpactor::restart(char *buf)
{
  auto *list = reinterpret_cast<double *>(buf);
  if (static_cast<int>(list[0]) != RESTART_VERSION)
    error->all(FLERR, "Fix peri/impactor: unknown restart data version {}", list[0]);
  cyl.c = Vec3(list[1], list[2], list[3]);
  for (int k = 0; k < 3; k++) {
    vel[k] = list[4 + k];
    fcontact[k] = list[7 + k];
    impulse[k] = list[10 + k];
  }
  ncontact = list[13];
  epenalty = list[14];
  if (list[15] != mass && comm->me == 0)
    error->warning(FLERR, "Fix peri/impactor: restart file has mass {}, the command's {} is used",
                   list[15], mass);
  if ((list[16] != 0.0) != penalty && comm->me == 0)
    error->warning(FLERR, "Fix peri/impactor: the restart file used another contact model");
  overlap_checked = true;
}

void FixPeriImpactor::clear_fatom()
{
  for (int i = 0; i < atom->nlocal; i++) fatom[i][0] = fatom[i][1] = fatom[i][2] = 0.0;
}

void FixPeriImpactor::grow_arrays(int nmax)
{
  const int old = fatom ? grown_ : 0;
  memory->grow(fatom, nmax, 3, "peri/impactor:fatom");
  for (int i = old; i < nmax; i++) fatom[i][0] = fatom[i][1] = fatom[i][2] = 0.0;
  grown_ = nmax;
  array_atom = fatom;
}

void FixPeriImpactor::copy_arrays(int i, int j, int)
{
  for (int k = 0; k < 3; k++) fatom[j][k] = fatom[i][k];
}

int FixPeriImpactor::pack_exchange(int i, double *buf)
{
  for (int k = 0; k < 3; k++) buf[k] = fatom[i][k];
  return 3;
}

int FixPeriImpactor::unpack_exchange(int nlocal, double *buf)
{
  for (int k = 0; k < 3; k++) fatom[nlocal][k] = buf[k];
  return 3;
}

double FixPeriImpactor::memory_usage()
{
  return 3.0 * atom->nmax * sizeof(double);
}
