// Entry point of pericrackplugin.so: registers the pericrack styles with the host LAMMPS.
#include "lammpsplugin.h"
#include "version.h"

#include "compute_crack_tip.h"
#include "fix_peri_energy.h"
#include "fix_peri_impactor.h"
#include "fix_peri_precut.h"
#include "fix_peri_timestep.h"
#include "pair_peri_lps_fast.h"
#include "pair_peri_pmb_fast.h"

using namespace LAMMPS_NS;

namespace {

template <class T> void *create(void *lmp, int argc, char **argv)
{
  return new T(static_cast<LAMMPS *>(lmp), argc, argv);
}

// the description every style shares; the caller sets the factory of its kind
lammpsplugin_t describe(const char *style, const char *name, const char *info, void *handle)
{
  lammpsplugin_t plugin;
  plugin.version = LAMMPS_VERSION;
  plugin.style = style;
  plugin.name = name;
  plugin.info = info;
  plugin.author = "pericrack developers";
  plugin.handle = handle;
  return plugin;
}

void add(void *lmp, void *handle, void *regfunc, const char *style, const char *name,
         const char *info, lammpsplugin_factory2 *creator)
{
  lammpsplugin_t plugin = describe(style, name, info, handle);
  plugin.creator.v2 = creator;
  (*reinterpret_cast<lammpsplugin_regfunc>(regfunc))(&plugin, lmp);
}

template <class T> void *create_pair(void *lmp) { return new T(static_cast<LAMMPS *>(lmp)); }

// pair styles are made by the one-argument factory (creator.v1)
void add_pair(void *lmp, void *handle, void *regfunc, const char *name, const char *info,
              lammpsplugin_factory1 *creator)
{
  lammpsplugin_t plugin = describe("pair", name, info, handle);
  plugin.creator.v1 = creator;
  (*reinterpret_cast<lammpsplugin_regfunc>(regfunc))(&plugin, lmp);
}

}    // namespace

extern "C" void lammpsplugin_init(void *lmp, void *handle, void *regfunc)
{
  add(lmp, handle, regfunc, "fix", "peri/precut", "pre-cut cracks in peridynamic bond families",
      &create<FixPeriPrecut>);
  add(lmp, handle, regfunc, "fix", "peri/impactor", "rigid cylindrical impactor with two-way contact",
      &create<FixPeriImpactor>);
  add(lmp, handle, regfunc, "fix", "peri/timestep", "stable PMB time step: set, guard, non-finite stop",
      &create<FixPeriTimestep>);
  add(lmp, handle, regfunc, "fix", "peri/energy", "energy budget: kinetic, strain, dissipated by breaking, contact",
      &create<FixPeriEnergy>);
  add(lmp, handle, regfunc, "compute", "crack/tip", "macro-crack tip, length and speed from a seed",
      &create<ComputeCrackTip>);
  add_pair(lmp, handle, regfunc, "peri/pmb/fast",
           "peri/pmb physics on a lattice grid of bond slots or from a bond cache",
           &create_pair<PairPeriPMBFast>);
  add_pair(lmp, handle, regfunc, "peri/lps/fast",
           "peri/lps physics with the partners and influences looked up once per re-neighbouring",
           &create_pair<PairPeriLPSFast>);
}
