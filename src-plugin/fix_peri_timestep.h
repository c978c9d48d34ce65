/* fix peri/timestep: the stable time step of PMB or LPS (Silling-Askari's form) from the actual bond
   families; sets the time step to a fraction of it, or guards a typed one, and stops a run before
   a non-finite value is written. See docs/reference/fix_peri_timestep.md. */
#ifndef PERICRACK_FIX_PERI_TIMESTEP_H
#define PERICRACK_FIX_PERI_TIMESTEP_H

#include "fix.h"
#include "host/peri_bonds.h"

#include <vector>

namespace LAMMPS_NS {

class FixPeriTimestep : public Fix {
 public:
  FixPeriTimestep(class LAMMPS *, int, char **);
  int setmask() override;
  void init() override;
  void setup_pre_force(int) override;
  void setup(int) override;
  void end_of_step() override;
  void reset_dt() override;
  double compute_vector(int) override;
  void write_restart(FILE *) override;
  void restart(char *) override;
  int pack_forward_comm(int, int *, double *, int, int *) override;
  void unpack_forward_comm(int, int, double *) override;

 private:
  double set_fraction = 0.0;    // > 0: the fix sets dt = set_fraction x dt_crit at each setup
  double limit = 1.0;           // dt above limit x dt_crit: error (or warning)
  bool warn_only = false;
  int finite_every = 1;         // check x, v, f for non-finite values every N steps (0: never)
  double speed_limit = 0.0;     // > 0: a particle faster than this stops the run (same steps)
  double dt_crit;               // smallest limit seen so far (bonds only break: it is the first)
  tagint binding_atom = 0;      // the atom that sets dt_crit
  bool measured = false;
  pericrack::PeriBonds bonds;
  bool lps = false;                 // the pair is peri/lps: its bound (docs), not PMB's
  std::vector<double> coupling;     // LPS: per atom (with ghosts), the dilatation coupling g_i

  void measure(int vflag);
  double lps_stiffness(int i) const;    // LPS: S_i of atom i (coupling of the ghosts known)
  const char *model() const { return lps ? "state-based LPS" : "bond-based PMB"; }
  void apply_set();
  void check_limit();
  void check_finite();
  void check_speed(double v2max);    // the largest squared speed over all ranks
};

}    // namespace LAMMPS_NS

#endif
