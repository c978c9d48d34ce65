/* fix peri/impactor: a rigid cylinder of finite mass in free translation that exchanges momentum
   with peridynamic particles (kinematic or penalty contact). See docs/reference/fix_peri_impactor.md. */
#ifndef PERICRACK_FIX_PERI_IMPACTOR_H
#define PERICRACK_FIX_PERI_IMPACTOR_H

#include "fix.h"
#include "geometry/cylinder.h"

#include <vector>

namespace LAMMPS_NS {

class FixPeriImpactor : public Fix {
 public:
  FixPeriImpactor(class LAMMPS *, int, char **);
  ~FixPeriImpactor() override;
  int setmask() override;
  void init() override;
  void setup(int) override;
  void initial_integrate(int) override;
  void post_integrate() override;
  void post_force(int) override;
  void final_integrate() override;
  void reset_dt() override;
  double compute_vector(int) override;
  // for fix peri/energy: the impactor's kinetic energy and the penalty contact's stored energy
  // (energy units; 0 for kinematic contact)
  double kinetic_energy() const;
  double contact_energy() const { return epenalty; }
  void write_restart(FILE *) override;
  void restart(char *) override;
  // per-atom contact force (3 columns), carried with the atoms between its step and the output
  void grow_arrays(int) override;
  void copy_arrays(int, int, int) override;
  int pack_exchange(int, double *) override;
  int unpack_exchange(int, double *) override;
  double memory_usage() override;

 private:
  pericrack::Cylinder cyl;     // box units; cyl.c is the impactor's position
  double mass;
  double vel[3];
  double fcontact[3] = {0, 0, 0};    // contact force on the impactor (last evaluation)
  double impulse[3] = {0, 0, 0};     // integral of the contact force over the run(s)
  double ncontact = 0.0, epenalty = 0.0;
  bool penalty = false;
  double kpenalty = 0.0;        // force density per penetration depth (force/length^4 in 3-D)
  double dtv = 0.0, dtf = 0.0;
  bool overlap_checked = false;
  double spacing = 0.0;         // particle spacing of the group (init)
  std::vector<int> touched;     // kinematic: local atoms with an approaching normal velocity
  bigint touched_step_ = -1;    // ... at this step (fatom is zero at all other atoms)
  std::vector<double> normals;  // their outward normals, 3 per atom
  double **fatom = nullptr;     // per-atom contact force on each particle (force units)
  int grown_ = 0;               // rows of fatom

  // the impactor's bounding box (centre, half extents along x, y, z) copied out of the fix for a
  // loop over the particles: no reloads after each store to their positions, no indexed axes
  struct Box {
    double cx, cy, cz, ex, ey, ez;
    bool periodic;
  };
  Box box() const;
  pericrack::SurfaceHit hit(const Box &b, const double *x) const;
  pericrack::SurfaceHit hit_near(const double *d) const;
  void clear_fatom();
  void contact_kinematic();
  void contact_penalty();
  void check_finite(const char *where) const;
  void check_overlap();
  void check_step_length();
};

}    // namespace LAMMPS_NS

#endif
