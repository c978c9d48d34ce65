// The fixes of the run, for the styles that work together (fix peri/energy reads the impactor,
// the peri/precut fixes share one run-damage reference, compute crack/tip reads it): typed lookups
// instead of scans of LAMMPS' fix list in each style.
#ifndef PERICRACK_HOST_FIXES_H
#define PERICRACK_HOST_FIXES_H

#include <string>
#include <vector>

namespace LAMMPS_NS {
class Fix;
class LAMMPS;
}    // namespace LAMMPS_NS

namespace pericrack {

// every fix, in the order of definition
std::vector<LAMMPS_NS::Fix *> all_fixes(LAMMPS_NS::LAMMPS *lmp);
// the fix of that ID, nullptr when none
LAMMPS_NS::Fix *find_fix(LAMMPS_NS::LAMMPS *lmp, const std::string &id);

// IDs of the fixes of that style whose per-atom state a restart file brought and no fix defined
// since has taken (the fix was not defined again after read_restart)
std::vector<std::string> unclaimed_restart_fixes(LAMMPS_NS::LAMMPS *lmp, const std::string &style);

// every fix of class T, in the order of definition
template <class T> std::vector<T *> fixes_of(LAMMPS_NS::LAMMPS *lmp)
{
  std::vector<T *> out;
  for (LAMMPS_NS::Fix *f : all_fixes(lmp))
    if (auto *t = dynamic_cast<T *>(f)) out.push_back(t);
  return out;
}
// the first fix of class T, nullptr when none
template <class T> T *first_fix_of(LAMMPS_NS::LAMMPS *lmp)
{
  for (LAMMPS_NS::Fix *f : all_fixes(lmp))
    if (auto *t = dynamic_cast<T *>(f)) return t;
  return nullptr;
}

}    // namespace pericrack

#endif
