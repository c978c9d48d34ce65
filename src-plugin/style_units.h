// The `units box|lattice` keyword shared by the pericrack styles.
#ifndef PERICRACK_STYLE_UNITS_H
#define PERICRACK_STYLE_UNITS_H

namespace LAMMPS_NS {
class LAMMPS;
}

namespace pericrack {

// Scans arg[first..narg) for `units box|lattice` (wherever it stands: it applies to every
// geometric value of the command) and returns the x, y, z scales: 1 for box, the lattice
// spacings for lattice (the default). Errors name the style; lattice units need a lattice command.
void units_scale(LAMMPS_NS::LAMMPS *lmp, int narg, char **arg, int first, const char *style,
                 double scale[3]);

}    // namespace pericrack

#endif
