/* compute crack/tip: in-situ tip, length and speed of the macro-crack grown from a seed point.
   See docs/reference/compute_crack_tip.md. */
#ifndef PERICRACK_COMPUTE_CRACK_TIP_H
#define PERICRACK_COMPUTE_CRACK_TIP_H

#include "compute.h"
#include "geometry/seed_line.h"
#include "host/peri_bonds.h"

#include <string>
#include <vector>

namespace LAMMPS_NS {

class ComputeCrackTip : public Compute {
 public:
  ComputeCrackTip(class LAMMPS *, int, char **);
  ~ComputeCrackTip() override;
  void init() override;
  void compute_vector() override;
  void compute_local() override;
  void compute_peratom() override;
  double memory_usage() override;

  enum { TIPX, TIPY, TIPZ, LENGTH, PATH, SPEED, NCRACK, TINIT, TEDGE,
         ARC, VCONT, VEFF, LCONT, LJUMP, NJUMP, NBRANCH, NBRANCHPT, CRAYLEIGH,
         ROOTX, ROOTY, ROOTZ, ROOTALONG, ROOTSITE, JUMPMAX, NSWITCH, NVALUES };
  enum { SITE_NONE = 0, SITE_TIP = 1, SITE_FLANK = 2 };    // where the path's root lies (ROOTSITE)

 private:
  pericrack::Vec3 seed_;                 // box units
  pericrack::SeedLine seeds_;            // seed_, or the segment from it along the notch (`notch`)
  double threshold_ = 0.3;
  enum { RUN, TOTAL, JOINED } damage_mode_ = RUN;    // which damage makes a particle cracked
  double link_ = -1.0, capture_ = -1.0;  // < 0: default, resolved in init()
  double init_len_ = -1.0, edge_ = -1.0;
  bool link_set_ = false, capture_set_ = false, init_set_ = false, edge_set_ = false;
  std::string region_id_;
  class Region *region_ = nullptr;
  bool have_dir_ = false;
  pericrack::Vec3 dir_;                  // unit vector
  bool faces_[3] = {true, true, false};  // boundary test along these axes
  pericrack::PeriBonds bonds_;
  class FixPeriPrecut *precut_ = nullptr;    // owner of the pre-cut reference volume, if any
  bool had_precut_ = false;                  // an earlier init found one
  std::vector<std::string> restart_precut_;  // the restart file's precut fixes not yet defined again
  double body_lo_[3], body_hi_[3];       // x0 bounding box of the group
  bool warned_seed_ = false;
  double spacing_ = 0.0;                 // particle spacing, from the largest volume
  // the crack path: main branch, its arc length, branches; jumps faster than jump_ x c_R
  int axis_ = -1;                        // thickness axis (-1: plain 3-D path)
  double through_ = 0.5;                 // fraction of the layers a path column must have cracked
  int through_n_ = 1;                    // ... as a count of layers (init)
  double resample_ = -1.0, branch_ = -1.0;    // < 0: default, resolved in init()
  double jump_ = 0.9, rayleigh_ = -1.0;  // rayleigh_ < 0: from the material (init)
  std::vector<double> polyline_;         // x y z arc of the main branch, for compute_local
  std::vector<double *> local_rows_;
  std::vector<tagint> member_tags_;      // IDs of the crack's members (latest invocation)
  double *flag_ = nullptr;               // per atom: 1 for a member of the tracked crack
  int nmax_ = 0;

  // history; see "advance once per timestep" in compute_vector()
  struct History {
    pericrack::Vec3 tip;
    double path = 0.0, time = 0.0, arc = 0.0, cont = 0.0, jump = 0.0, jump_max = 0.0;
    int njump = 0;
    bool timed = false;
    pericrack::Vec3 root;        // the path's root, once there is one (rooted)
    bool rooted = false;
    int nswitch = 0;             // times the tracked crack became another one (its root elsewhere)
  };
  bigint step_ = -1;
  History cur_, base_;
  double t_init_ = -1.0, t_edge_ = -1.0;

  double damage_of(int i, double intact, bool run_only) const;
  double material_rayleigh();
};

}    // namespace LAMMPS_NS

#endif
