// Keyword checks shared by the pericrack styles.
#ifndef PERICRACK_STYLE_ARGS_H
#define PERICRACK_STYLE_ARGS_H

#include <set>
#include <string>

namespace LAMMPS_NS {
class LAMMPS;
}

namespace pericrack {

// The keywords of one command as its parsing loop meets them: a keyword given a second time is
// an error naming it (otherwise the last value would silently win). `style` starts the message,
// e.g. "Fix peri/impactor".
class KeywordOnce {
 public:
  KeywordOnce(LAMMPS_NS::LAMMPS *lmp, const char *style) : lmp_(lmp), style_(style) {}
  void see(const std::string &key);

 private:
  LAMMPS_NS::LAMMPS *lmp_;
  std::string style_;
  std::set<std::string> seen_;
};

// PERI takes the lattice constant (xlattice) for the particle spacing: in the partial-volume
// factor of bonds near the horizon and in the contact distance. Empty when the current lattice
// can give it, else what is wrong (the default lattice "none 1.0" would mean a spacing of 1).
std::string lattice_problem(LAMMPS_NS::LAMMPS *lmp);

}    // namespace pericrack

#endif
