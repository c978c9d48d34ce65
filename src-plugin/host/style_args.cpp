#include "host/style_args.h"

#include "domain.h"
#include "error.h"
#include "lattice.h"
#include "utils.h"
#include "lammps.h"

namespace pericrack {

void KeywordOnce::see(const std::string &key)
{
  if (!seen_.insert(key).second)
    lmp_->error->all(FLERR, "{}: keyword {} given twice (each keyword may appear only once)", style_, key);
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
