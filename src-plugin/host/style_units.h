// The `units box|lattice` keyword shared by the pericrack styles.
#ifndef PERICRACK_STYLE_UNITS_H
#define PERICRACK_STYLE_UNITS_H

#include <initializer_list>

namespace LAMMPS_NS {
class LAMMPS;
}

namespace pericrack {

// Scans arg[first..narg) for `units box|lattice` (wherever it stands: it applies to every
// geometric value of the command) and returns the x, y, z scales: 1 for box, the lattice
// spacings for lattice (the default). Errors name the style; lattice units need a lattice command.
// `scaled` names the style's keywords whose values the scales multiply: when the command gives
// one of them, leaves `units` out (lattice by default, not chosen) under a LAMMPS units style
// other than lj and the lattice spacing is not 1, rank 0 warns that the values are scaled (in an
// SI script `velocity 0 -32 0` would be 0.032 m/s at a 1 mm lattice) and names `units box`.
void units_scale(LAMMPS_NS::LAMMPS *lmp, int narg, char **arg, int first, const char *style,
                 double scale[3], std::initializer_list<const char *> scaled = {});

}    // namespace pericrack

#endif
