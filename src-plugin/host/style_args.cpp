#include "host/style_args.h"
#include "host/peri_bonds.h"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstdlib>
#include <cstring>

#include "domain.h"
#include "error.h"
#include "atom.h"
#include "comm.h"
#include "lattice.h"
#include "update.h"
#include "utils.h"
#include "lammps.h"

namespace pericrack {

void Args::fail(const std::string &key, const std::string &what) const
{
  lmp_->error->all(FLERR, "{} {}: {}", style_, key, what);
}

void Args::need(int iarg, int n) const
{
  if (iarg + n >= narg_) fail(arg_[iarg], fmt::format("needs {} value(s), got {}", n, narg_ - iarg - 1));
}

double Args::number(int k, const std::string &key) const
{
  if (k >= narg_) fail(key, "is missing a value");
  if (!LAMMPS_NS::utils::is_double(arg_[k])) fail(key, fmt::format("expects a number, not '{}'", arg_[k]));
  const double v = LAMMPS_NS::utils::numeric(FLERR, arg_[k], false, lmp_);
  if (!std::isfinite(v)) fail(key, fmt::format("value {} is not finite", arg_[k]));
  return v;
}

double Args::positive(int k, const std::string &key) const
{
  const double v = number(k, key);
  if (!(v > 0.0)) fail(key, fmt::format("must be positive, not {}", arg_[k]));
  return v;
}

double Args::non_negative(int k, const std::string &key) const
{
  const double v = number(k, key);
  if (!(v >= 0.0)) fail(key, fmt::format("must be non-negative, not {}", arg_[k]));
  return v;
}

int Args::integer(int k, const std::string &key, int lo) const
{
  if (k >= narg_) fail(key, "is missing a value");
  if (!LAMMPS_NS::utils::is_integer(arg_[k])) fail(key, fmt::format("expects an integer, not '{}'", arg_[k]));
  const long long v = std::strtoll(arg_[k], nullptr, 10);
  if (v < lo || v > 2147483647LL) fail(key, fmt::format("must be an integer of at least {}, not {}", lo, arg_[k]));
  return static_cast<int>(v);
}

int Args::one_of(int k, const std::string &key, std::initializer_list<const char *> words) const
{
  if (k >= narg_) fail(key, "is missing a value");
  int i = 0;
  std::string list;
  for (const char *w : words) {
    if (std::strcmp(arg_[k], w) == 0) return i;
    list += (i ? (i + 1 == static_cast<int>(words.size()) ? " or " : ", ") : "") + std::string(w);
    i++;
  }
  fail(key, fmt::format("must be {}, not '{}'", list, arg_[k]));
  return -1;
}

void Args::once(const std::string &key)
{
  if (!seen_.insert(key).second) fail(key, "given twice (each keyword may appear only once)");
}

double check_particle_volumes(LAMMPS_NS::LAMMPS *lmp, int groupbit, const char *style)
{
  const LAMMPS_NS::Atom *atom = lmp->atom;
  double mine[2] = {INFINITY, INFINITY}, all[2];    // the smallest volume and minus the largest
  for (int i = 0; i < atom->nlocal; i++)
    if (atom->mask[i] & groupbit) {
      mine[0] = std::min(mine[0], atom->vfrac[i]);
      mine[1] = std::min(mine[1], -atom->vfrac[i]);
    }
  MPI_Allreduce(mine, all, 2, MPI_DOUBLE, MPI_MIN, lmp->world);
  const double vmin = all[0], vmax = -all[1];
  if (!(vmin <= vmax) || !lattice_problem(lmp).empty()) return vmin;    // no atoms, or no lattice
  const double lc = lmp->domain->lattice->xlattice, v0 = lc * lc * lc;
  // a factor 8 in volume is a factor 2 in spacing: no lattice of PERI's points is that far off
  if (lmp->comm->me == 0 && (!(vmin > v0 / 8.0) || !(vmax < 8.0 * v0)))
    lmp->error->warning(FLERR, "{}: particle volumes {:.6g} to {:.6g} are far from the lattice spacing "
                               "cubed, {:.6g} (PERI's default volume is 1: set ... volume)",
                        style, vmin, vmax, v0);
  return vmin;
}

void require_verlet(LAMMPS_NS::LAMMPS *lmp, const char *style)
{
  if (LAMMPS_NS::utils::strmatch(lmp->update->integrate_style, "^respa"))
    lmp->error->all(FLERR, "{} does not support run_style respa (it does its set-up and per-step work "
                           "in the hooks of run_style verlet): use run_style verlet", style);
}

void check_coefficients(LAMMPS_NS::LAMMPS *lmp, char **arg, std::initializer_list<const char *> names,
                        int npositive, const char *style)
{
  int k = 0;
  for (const char *name : names) {
    const double v = LAMMPS_NS::utils::numeric(FLERR, arg[2 + k], false, lmp);
    if (!std::isfinite(v) || (k < npositive && !(v > 0.0)))
      lmp->error->all(FLERR, "{}: {} must be {}, not {}", style, name,
                      k < npositive ? "positive and finite" : "finite", arg[2 + k]);
    k++;
  }
}

VolumeRange volume_range(LAMMPS_NS::LAMMPS *lmp)
{
  // smallest and (as minus the smallest of -vfrac) largest, in one MPI_MIN reduction
  const LAMMPS_NS::Atom *atom = lmp->atom;
  double mine[2] = {DBL_MAX, DBL_MAX}, all[2];
  for (int i = 0; i < atom->nlocal; i++) {
    mine[0] = std::min(mine[0], atom->vfrac[i]);
    mine[1] = std::min(mine[1], -atom->vfrac[i]);
  }
  MPI_Allreduce(mine, all, 2, MPI_DOUBLE, MPI_MIN, lmp->world);
  return {all[0], -all[1]};
}

double lattice_spacing(LAMMPS_NS::LAMMPS *lmp, const char *style)
{
  const std::string why = lattice_problem(lmp);
  if (!why.empty()) lmp->error->all(FLERR, "{} requires {}", style, why);
  return lmp->domain->lattice->xlattice;
}

std::string lattice_problem(LAMMPS_NS::LAMMPS *lmp)
{
  const LAMMPS_NS::Lattice *lat = lmp->domain->lattice;
  const std::string need = "a lattice command giving the particle spacing, PERI's lattice constant "
                           "(e.g. 'lattice sc 0.001'";
  if (lat == nullptr) return need + ")";
  if (lat->style == LAMMPS_NS::Lattice::NONE)
    return need + fmt::format("), not lattice style none (its constant {} is no spacing; none is "
                              "the default until a lattice command, also in decks that read a "
                              "data or restart file)",
                              lat->xlattice);
  if (!(lat->xlattice > 0.0)) return need + ", positive)";
  return "";
}

}    // namespace pericrack
