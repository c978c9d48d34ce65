#include "host/fixes.h"
#include "host/peri_bonds.h"

#include "fix.h"
#include "lammps.h"
#include "modify.h"

using namespace LAMMPS_NS;

namespace pericrack {

std::vector<Fix *> all_fixes(LAMMPS *lmp)
{
  Modify *modify = lmp->modify;
  return std::vector<Fix *>(modify->fix, modify->fix + modify->nfix);
}

Fix *find_fix(LAMMPS *lmp, const std::string &id)
{
#if PERICRACK_HOST_NEW_API
  return lmp->modify->get_fix_by_id(id);
#else
  const int ifix = lmp->modify->find_fix(id);
  return ifix < 0 ? nullptr : lmp->modify->fix[ifix];
#endif
}

}    // namespace pericrack
