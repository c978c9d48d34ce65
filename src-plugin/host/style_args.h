// Keyword checks shared by the pericrack styles.
#ifndef PERICRACK_STYLE_ARGS_H
#define PERICRACK_STYLE_ARGS_H

#include <initializer_list>
#include <set>
#include <string>

namespace LAMMPS_NS {
class LAMMPS;
}

namespace pericrack {

// The words of one command (arg[0..narg)) as its parsing loop reads them, for every pericrack
// style: errors of the form "<style> <keyword>: ..." naming what is wrong. `style` starts each
// message, e.g. "Fix peri/impactor".
class Args {
 public:
  Args(LAMMPS_NS::LAMMPS *lmp, int narg, char **arg, const char *style)
      : lmp_(lmp), narg_(narg), arg_(arg), style_(style) {}
  // the keyword at arg[iarg] needs n values after it
  void need(int iarg, int n) const;
  // arg[k], a value of keyword `key`: a finite number
  double number(int k, const std::string &key) const;
  double positive(int k, const std::string &key) const;        // > 0
  double non_negative(int k, const std::string &key) const;    // >= 0
  // arg[k], an integer of at least `lo`
  int integer(int k, const std::string &key, int lo) const;
  // arg[k], one of `words`: its index
  int one_of(int k, const std::string &key, std::initializer_list<const char *> words) const;
  // a keyword given a second time is an error naming it (otherwise the last value would silently win)
  void once(const std::string &key);
  // an error "<style> <key>: <what>" on every rank (does not return)
  void fail(const std::string &key, const std::string &what) const;

 private:
  LAMMPS_NS::LAMMPS *lmp_;
  int narg_;
  char **arg_;
  std::string style_;
  std::set<std::string> seen_;
};

// PERI takes the lattice constant (xlattice) for the particle spacing: in the partial-volume
// factor of bonds near the horizon and in the contact distance. Empty when the current lattice
// can give it, else what is wrong (the default lattice "none 1.0" would mean a spacing of 1).
std::string lattice_problem(LAMMPS_NS::LAMMPS *lmp);
// A warning (rank 0) when the particle volumes of the group are far from the lattice spacing
// cubed (PERI's default volume is 1 in the box's units: a deck without `set ... volume` has
// forces far too large and diverges); no warning without a usable lattice. Returns the group's
// smallest particle volume (infinity without atoms). Collective.
double check_particle_volumes(LAMMPS_NS::LAMMPS *lmp, int groupbit, const char *style);

// An error unless the run style is verlet: the styles do their set-up and per-step work in its
// hooks, which run_style respa does not call.
void require_verlet(LAMMPS_NS::LAMMPS *lmp, const char *style);

// The lattice spacing; an error "<style> requires <the problem>" when the lattice cannot give it.
double lattice_spacing(LAMMPS_NS::LAMMPS *lmp, const char *style);

// The coefficients of a pair_coeff line (arg[2] onwards, one per name), which the host's PERI
// styles take as they come: the first npositive must be positive and finite, the others finite;
// else an error "<style>: <name> must be ..., not <word>". Call before the host's coeff().
void check_coefficients(LAMMPS_NS::LAMMPS *lmp, char **arg, std::initializer_list<const char *> names,
                        int npositive, const char *style);

// The smallest and largest particle volume over all ranks' local atoms (DBL_MAX and -DBL_MAX
// without atoms). Collective.
struct VolumeRange {
  double lo, hi;
};
VolumeRange volume_range(LAMMPS_NS::LAMMPS *lmp);

}    // namespace pericrack

#endif
