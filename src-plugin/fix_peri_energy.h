/* fix peri/energy: the energy budget of a bond-based PMB or state-based LPS run in energy units of the body
   (kinetic, strain energy of the intact bonds, energy dissipated by bond breaking, impactor and
   contact), globally and per particle. See docs/reference/fix_peri_energy.md. */
#ifndef PERICRACK_FIX_PERI_ENERGY_H
#define PERICRACK_FIX_PERI_ENERGY_H

#include "fix.h"
#include "host/peri_bonds.h"

#include <string>
#include <vector>

namespace LAMMPS_NS {

class FixPeriEnergy : public Fix {
 public:
  FixPeriEnergy(class LAMMPS *, int, char **);
  ~FixPeriEnergy() override;
  int setmask() override;
  void init() override;
  void setup(int) override;
  void end_of_step() override;
  double compute_vector(int) override;

  void write_restart(FILE *) override;
  void restart(char *) override;
  double memory_usage() override;
  void grow_arrays(int) override;
  void copy_arrays(int, int, int) override;
  int pack_exchange(int, double *) override;
  int unpack_exchange(int, double *) override;
  int pack_restart(int, double *) override;
  void unpack_restart(int, int) override;
  int size_restart(int) override { return 2; }
  int maxsize_restart() override { return 2; }

  // the global vector, 0-based
  enum {
    KE = 0, STRAIN, DISSIPATED, IMP_KE, CONTACT_E, TOTAL, BODY_WORK, RESIDUAL, NBROKEN, E_REF,
    NLOST, BREAK_STEP, NVEC
  };

 private:
  int peratom_every = 0;              // per-atom strain energy density refreshed every N steps (0: no array)
  std::string impactor_id;            // optional fix peri/impactor
  class FixPeriImpactor *impactor = nullptr;    // found again in every init()
  pericrack::PeriBonds bonds;         // found again in every init()
  double **kspring = nullptr, **cut = nullptr;    // the pair's coefficients (pericrack::pmb_coeffs)
  double half_lc = 0.0;               // half the lattice spacing (peri/pmb's partial volume)
  pericrack::LpsCoeffs lps;           // peri/lps: its moduli and horizon (bulk null for PMB)

  // accumulated over all ranks (identical everywhere) and this rank's part not yet summed
  double diss_all = 0.0, diss_pending = 0.0;
  double broken_all = 0.0, broken_pending = 0.0;    // in bonds: each broken half counts 1/2
  double lost_all = 0.0, lost_pending = 0.0;        // halves whose partner was out of sight
  double step_all = 0.0, step_pending = 0.0;        // breaking-step work (see the doc page)
  double step_next = 0.0;             // this rank's part of it due in the next step's drift
  bool ref_set = false;               // the reference energies of the first run are set
  double e_ref = 0.0, body_ref = 0.0;

  // per atom: output columns [STRAIN_D, DISS_D] (energy per unit volume), and the snapshot of
  // the intact partners (global IDs, sorted) at the last detection
  enum { STRAIN_D = 0, DISS_D = 1, NOUT = 2 };
  double **out = nullptr;
  tagint **snap = nullptr;
  int *nsnap = nullptr;
  int width = 0;                      // columns of snap (>= PERI's maxpartner once built)
  bool snap_valid = false;

  bigint stamp = -1;                  // step of the values in vec
  double vec[NVEC];
  std::vector<tagint> scratch;

  void ensure_width();
  void take_snapshot();
  void detect_broken();
  void compute_energies(bool peratom);
  enum { NMORE = 2 };    // values a compute_energies() reduces beside the pending sums
  void commit(double *more = nullptr, int n = 0);
  double half_bond_density(int i, int j, double r0, double *fdens = nullptr) const;
  // peri/lps: one bond of i at the current positions (omega, extension, V_j lambda), the
  // dilatation of i over its intact bonds, the strain energy density W_i, and the deviatoric share
  // of W_i of the bond i->j (the energy a breaking bond takes, see the doc page)
  struct LpsBond {
    double omega, e, vlam;
  };
  LpsBond lps_bond(int i, int j, double r0) const;
  double lps_dilatation(int i) const;
  double lps_density(int i) const;
  double lps_bond_density(int i, int j, double r0, double theta) const;
};

}    // namespace LAMMPS_NS

#endif
