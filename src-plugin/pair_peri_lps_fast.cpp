#include "pair_peri_lps_fast.h"

#include "host/style_args.h"
#include "lps/lps.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "force.h"
#include "lattice.h"
#include "memory.h"
#include "neighbor.h"

#include <algorithm>
#include <cfloat>
#include <cmath>

using namespace LAMMPS_NS;
using namespace pericrack::fastpair;

PairPeriLPSFast::PairPeriLPSFast(LAMMPS *lmp) : PairPeriLPS(lmp) {}

// pair_style peri/lps/fast (no keywords)
void PairPeriLPSFast::settings(int narg, char **arg)
{
  if (narg > 0) error->all(FLERR, "Pair style peri/lps/fast takes no arguments, not {}", arg[0]);
  have_ = false;
}

// The coefficients of peri/lps (K, G, horizon, s00, alpha), which that style takes as they come: a
// non-positive modulus, horizon or s00 or a non-finite value gives a body without meaning.
void PairPeriLPSFast::coeff(int narg, char **arg)
{
  if (narg == 7)
    pericrack::check_coefficients(lmp, arg, {"bulk modulus K", "shear modulus G", "horizon delta", "critical stretch s00",
                                  "alpha"}, 4, "Pair style peri/lps/fast");
  PairPeriLPS::coeff(narg, arg);
}

void PairPeriLPSFast::init_style()
{
  pericrack::lattice_spacing(lmp, "Pair style peri/lps/fast");
  // peri/lps's checks, its bond fix and its neighbour list (the contact pairs come from it)
  PairPeriLPS::init_style();
  bonds_ = pericrack::PeriBonds::find(lmp);
  if (!bonds_.valid()) error->all(FLERR, "Pair style peri/lps/fast found no PERI_NEIGH fix");
  bonds_.sum_as_lps();
  lc_ = domain->lattice->xlattice;
  const pericrack::LpsCoeffs c = pericrack::lps_coeffs(this);
  // one type and one volume over all ranks
  const pericrack::VolumeRange vol = pericrack::volume_range(lmp);
  bonds_path_.configure(bonds_, c, lc_, atom->ntypes == 1 && vol.lo == vol.hi);
  contact_coeffs_.fill(atom->ntypes, setflag, c.cut, [&](int i, int, int a, int b) {
    return pericrack::lps::contact_stiffness(c.bulk[i][i], c.cut[a][b] * c.cut[a][b]);
  });
  have_ = false;
  if (comm->me == 0) utils::logmesg(lmp, "peri/lps/fast: partners and influences looked up at each re-neighbouring\n");
}

bool PairPeriLPSFast::stale() const
{
  return !have_ || neighbor->ago == 0 || atom->nlocal != c_nlocal_ || atom->nghost != c_nghost_ ||
      !bonds_.rows().same_storage(c_rows_) || bonds_.built() != c_built_;
}

void PairPeriLPSFast::rebuild()
{
  const AtomView atoms = atom_view(atom);
  const bool periodic = domain->xperiodic || domain->yperiodic || domain->zperiodic;
  bonds_path_.build(atoms, domain, periodic);
  contacts_.rebuild(atoms, list, domain, lc_, neighbor->skin, true, nullptr);
  have_ = true;
  c_nlocal_ = atoms.nlocal;
  c_nghost_ = atoms.nghost;
  c_rows_ = bonds_.rows();
  c_built_ = bonds_.built();
  nbuilds_++;
}

void PairPeriLPSFast::compute(int eflag, int vflag)
{
  ev_init(eflag, vflag);
  if (stale()) rebuild();

  // peri/lps's per-atom arrays (the dilatation is sent to the ghosts by its forward communication)
  if (atom->nmax > nmax) {
    memory->destroy(s0_new);
    memory->destroy(theta);
    nmax = atom->nmax;
    memory->create(s0_new, nmax, "pair:s0_new");
    memory->create(theta, nmax, "pair:theta");
  }

  const AtomView atoms = atom_view(atom);
  Step step;
  step.pair = this;
  step.domain = domain;
  step.eflag = eflag;
  step.newton_pair = force->newton_pair;
  step.periodic = domain->xperiodic || domain->yperiodic || domain->zperiodic;

  // as peri/lps: the contact forces, the dilatation (sent to the ghosts; the weighted volume too
  // at a re-neighbouring), the volumetric energy, the bond forces
  contacts_.forces(atoms, list, contact_coeffs_, lc_, step, nullptr);
  bonds_path_.dilatation(atoms, bonds_.weighted_volumes(), theta, step);
  pericrack::forward_comm(lmp, this);
  if (neighbor->ago == 0) bonds_.send_weighted_volume();
  if (eflag) {
    const pericrack::LpsCoeffs c = pericrack::lps_coeffs(this);
    for (int i = 0; i < atoms.nlocal; i++) {
      const int t = atoms.type[i];
      const double w = pericrack::lps::volumetric_energy(c.bulk[t][t], theta[i]);
      if (eflag_global) eng_vdwl += w;
      if (eflag_atom) eatom[i] += w;
    }
  }
  bonds_path_.forces(atoms, bonds_.weighted_volumes(), theta, step, s0_new);
}

double PairPeriLPSFast::memory_usage()
{
  return PairPeriLPS::memory_usage() + bonds_path_.memory_bytes() + contacts_.memory_bytes();
}
