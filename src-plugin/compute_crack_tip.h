/* compute crack/tip: in-situ tip, length and speed of the macro-crack grown from a seed point.
   See doc/compute_crack_tip.md. */
#ifndef PERICRACK_COMPUTE_CRACK_TIP_H
#define PERICRACK_COMPUTE_CRACK_TIP_H

#include "compute.h"
#include "geometry/vec3.h"
#include "peri_bonds.h"

#include <string>
#include <vector>

namespace LAMMPS_NS {

class ComputeCrackTip : public Compute {
 public:
  ComputeCrackTip(class LAMMPS *, int, char **);
  ~ComputeCrackTip() override;
  void init() override;
  void compute_vector() override;
  double memory_usage() override;

  enum { TIPX, TIPY, TIPZ, LENGTH, PATH, SPEED, NCRACK, TINIT, TEDGE, NVALUES };

 private:
  pericrack::Vec3 seed_;                 // box units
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
  double body_lo_[3], body_hi_[3];       // x0 bounding box of the group
  bool warned_seed_ = false;

  // history; see "advance once per timestep" in compute_vector()
  bigint step_ = -1;
  pericrack::Vec3 cur_tip_, base_tip_;
  double cur_path_ = 0.0, base_path_ = 0.0;
  double cur_time_ = 0.0, base_time_ = 0.0;
  bool cur_timed_ = false, base_timed_ = false;
  double t_init_ = -1.0, t_edge_ = -1.0;

  double damage_of(int i, bool run_only) const;
  double number(int iarg, int narg, char **arg, const char *key);
};

}    // namespace LAMMPS_NS

#endif
