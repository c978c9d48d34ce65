/* fix peri/precut: notches and micro-cracks as finite crack planes that cut peridynamic bonds
   before the run. See docs/reference/fix_peri_precut.md. */
#ifndef PERICRACK_FIX_PERI_PRECUT_H
#define PERICRACK_FIX_PERI_PRECUT_H

#include "fix.h"
#include "geometry/crack_rect.h"
#include "host/peri_bonds.h"

#include <string>
#include <vector>

namespace LAMMPS_NS {

class FixPeriPrecut : public Fix {
 public:
  FixPeriPrecut(class LAMMPS *, int, char **);
  ~FixPeriPrecut() override;
  int setmask() override;
  void init() override;
  void setup_pre_force(int) override;
  void setup(int) override;
  void min_setup(int vflag) override { setup(vflag); }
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
  int size_restart(int) override { return NSTATE + 1; }
  int maxsize_restart() override { return NSTATE + 1; }

  // The peri/precut fix that owns the reference volume of the run-only damage: the first one
  // defined; nullptr without any. Every peri/precut fix and compute crack/tip read it from there.
  static FixPeriPrecut *owner(LAMMPS *lmp);
  // Partner volume of local atom i left after every fix's cuts: the reference of the run-only
  // damage (valid on the owner once the cuts are applied).
  double reference_volume(int i) const { return work[i][REF]; }
  // The count of intact partners of every local atom now, on the owner: counted once per timestep
  // of a run for every reader (this fix's run damage, compute crack/tip); recounted at each setup
  // (its force evaluation may break bonds, its cuts remove some).
  const int *intact_counts();
  // The intact partner volume of local atom i, which has `count` intact partners now
  // (intact_counts()), on the owner: summed again only where the count changed since the last
  // sum (bonds only break within a run; each run's set-up forgets every sum).
  double intact_volume(int i, int count);

 private:
  std::vector<pericrack::CrackRect> cracks_;    // box units, given and generated
  bool ignore_damage = false;                   // cut bonds left out of compute damage/atom
  bool wvolume_all = false;                     // state-based: m_i keeps the cut bonds
  bool applied = false;                         // cut done (also restored from restart)
  bool restored = false;                        // state read from a restart file
  double bonds_cut = 0.0, unused_cracks = 0.0;
  bool pending = false;                         // cut in this setup, not yet in the reference
  bool ref_ready = false;                       // owner: the reference volume is set
  bigint refreshed_step = -1;                   // owner: step of the last run-damage refresh
  pericrack::PeriBonds bonds;                   // found again in every init()
  FixPeriPrecut *owner_ = nullptr;              // found again in every init()
  std::vector<int> counts_;                     // owner: intact_counts() of ...
  bigint counted_step_ = -1, counted_builds_ = -1;    // ... this step (-1: none) and neighbour build
  // per atom, the output (array_atom): [INIT] initial damage of this fix's cuts, [RUN] damage
  // from the run only; the work: [CUT] partner volume this fix cut, and on the owner only
  // [REF] partner volume left after all cuts, [NINTACT] intact partners at the last refresh,
  // and the sum of intact_volume(): [VINTACT] the intact volume at [VCOUNT] intact partners (-1:
  // none), which restarts do not keep (NSTATE: the columns of a restart)
  enum { INIT = 0, RUN = 1, NOUT = 2 };
  enum { CUT = 0, REF = 1, NINTACT = 2, VCOUNT = 3, VINTACT = 4, NWORK = 5, NCOL = NOUT + NWORK };
  enum { NSTATE = NOUT + NINTACT + 1 };
  double **out = nullptr, **work = nullptr;

  int pack_columns(int i, double *buf, int n) const;
  int unpack_columns(int i, const double *buf, int n);
  int parse_random(int iarg, int narg, char **arg, double scale);
  void add_crack(const std::vector<std::string> &words, const std::string &where, double scale);
  void read_file(const std::string &name);
  void write_file(const std::string &name) const;
  void apply_cuts(int vflag);
  void warn_moved_body();
  void settle_cuts();
  void refresh_run_damage();
  void update_run_damage();
};

}    // namespace LAMMPS_NS

#endif
