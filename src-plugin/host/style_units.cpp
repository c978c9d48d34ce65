#include "host/style_units.h"

#include "host/style_args.h"

#include "comm.h"
#include "domain.h"
#include "error.h"
#include "lattice.h"
#include "lammps.h"
#include "update.h"

#include <cstring>
#include <string>

namespace pericrack {

void units_scale(LAMMPS_NS::LAMMPS *lmp, int narg, char **arg, int first, const char *style,
                 double scale[3], std::initializer_list<const char *> scaled)
{
  bool lattice_units = true, given = false;
  for (int i = first; i < narg - 1; i++)
    // the value of a keyword that names a region (a region may be called units)
    if (strcmp(arg[i], "region") == 0 || strcmp(arg[i], "exclude") == 0) i++;
    else if (strcmp(arg[i], "units") == 0) {
      given = true;
      if (strcmp(arg[i + 1], "box") == 0) lattice_units = false;
      else if (strcmp(arg[i + 1], "lattice") == 0) lattice_units = true;
      else lmp->error->all(FLERR, "{} units must be box or lattice, not '{}'", style, arg[i + 1]);
    }
  scale[0] = scale[1] = scale[2] = 1.0;
  if (!lattice_units) return;
  // the default lattice "none" has scale 1, which would silently mean box units
  if (!lattice_problem(lmp).empty())
    lmp->error->all(FLERR, "{} with units lattice needs a lattice command (or use units box)", style);
  const LAMMPS_NS::Lattice *lat = lmp->domain->lattice;
  scale[0] = lat->xlattice;
  scale[1] = lat->ylattice;
  scale[2] = lat->zlattice;

  // lattice units by default in a script of physical units: almost surely box values meant
  const char *ustyle = lmp->update->unit_style;
  if (given || lmp->comm->me != 0 || ustyle == nullptr || strcmp(ustyle, "lj") == 0) return;
  if (scale[0] == 1.0 && scale[1] == 1.0 && scale[2] == 1.0) return;
  std::string keys;
  for (int i = 3; i < narg; i++)
    for (const char *k : scaled)
      if (strcmp(arg[i], k) == 0 && keys.find(std::string(" ") + k + ",") == std::string::npos)
        keys += std::string(" ") + k + ",";
  if (keys.empty()) return;
  keys.pop_back();
  lmp->error->warning(FLERR,
                      "{}: the values of{} are in lattice units (keyword units not given: the "
                      "default units lattice) under units {}, so they are multiplied by the lattice "
                      "spacing {}; write units box if they are in {} units (units lattice silences this)",
                      style, keys, ustyle, scale[0], ustyle);
}

}    // namespace pericrack
