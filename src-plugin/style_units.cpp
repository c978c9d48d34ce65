#include "style_units.h"

#include "domain.h"
#include "error.h"
#include "lattice.h"
#include "lammps.h"

#include <cstring>

namespace pericrack {

void units_scale(LAMMPS_NS::LAMMPS *lmp, int narg, char **arg, int first, const char *style,
                 double scale[3])
{
  bool lattice_units = true;
  for (int i = first; i < narg - 1; i++)
    if (strcmp(arg[i], "units") == 0) {
      if (strcmp(arg[i + 1], "box") == 0) lattice_units = false;
      else if (strcmp(arg[i + 1], "lattice") == 0) lattice_units = true;
      else lmp->error->all(FLERR, "{} units must be box or lattice, not '{}'", style, arg[i + 1]);
    }
  scale[0] = scale[1] = scale[2] = 1.0;
  if (!lattice_units) return;
  const LAMMPS_NS::Lattice *lat = lmp->domain->lattice;
  // the default lattice "none" has scale 1, which would silently mean box units
  if (lat == nullptr || lat->style == 0 || lat->xlattice <= 0.0)
    lmp->error->all(FLERR, "{} with units lattice needs a lattice command (or use units box)", style);
  scale[0] = lat->xlattice;
  scale[1] = lat->ylattice;
  scale[2] = lat->zlattice;
}

}    // namespace pericrack
