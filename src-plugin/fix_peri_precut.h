/* fix peri/precut: notches and micro-cracks as finite crack planes that cut peridynamic bonds
   before the run. See doc/fix_peri_precut.md. */
#ifndef PERICRACK_FIX_PERI_PRECUT_H
#define PERICRACK_FIX_PERI_PRECUT_H

#include "fix.h"
#include "geometry/crack_rect.h"
#include "peri_bonds.h"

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
  int size_restart(int) override { return 5; }
  int maxsize_restart() override { return 5; }

  // Partner volume of local atom i left after cutting: the reference of the run-only damage.
  double reference_volume(int i) const;

 private:
  std::vector<pericrack::CrackRect> cracks_;    // box units, given and generated
  bool ignore_damage = false;                   // cut bonds left out of compute damage/atom
  bool applied = false;                         // cut done (also restored from restart)
  double bonds_cut = 0.0, unused_cracks = 0.0;
  pericrack::PeriBonds bonds;                   // found again in every init()
  double **damage = nullptr;    // per atom: [0] initial damage, [1] damage from the run only
  // per atom: [0] partner volume left after cutting, [1] intact partners at the last refresh
  double **keep = nullptr;

  int parse_random(int iarg, int narg, char **arg, double scale);
  void add_crack(const std::vector<std::string> &words, const std::string &where, double scale);
  void read_file(const std::string &name);
  void write_file(const std::string &name) const;
  void apply_cuts(int vflag);
  void update_run_damage();
  int intact_count(int i) const;
};

}    // namespace LAMMPS_NS

#endif
