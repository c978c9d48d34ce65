#include "host/fixes.h"
#include "host/peri_bonds.h"

#include "fix.h"
#include "lammps.h"
#include "modify.h"

using namespace LAMMPS_NS;

namespace pericrack {

namespace {
// the restart file's fix records are protected members of Modify
struct ModifyAccess : Modify {
  static char **Modify::*ptr_id() { return &ModifyAccess::id_restart_peratom; }
  static char **Modify::*ptr_style() { return &ModifyAccess::style_restart_peratom; }
  static int *Modify::*ptr_used() { return &ModifyAccess::used_restart_peratom; }
};
}    // namespace

std::vector<std::string> unclaimed_restart_fixes(LAMMPS *lmp, const std::string &style)
{
  Modify *m = lmp->modify;
  std::vector<std::string> out;
  char **ids = m->*ModifyAccess::ptr_id(), **styles = m->*ModifyAccess::ptr_style();
  int *used = m->*ModifyAccess::ptr_used();
  for (int i = 0; i < m->nfix_restart_peratom; i++)
    if (!used[i] && style == styles[i]) out.emplace_back(ids[i]);
  return out;
}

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
