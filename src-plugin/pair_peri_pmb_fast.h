// pair_style peri/pmb/fast: the physics of LAMMPS' peri/pmb, evaluated on a lattice grid of bond slots
// (uniform case) or from a bond cache.
//
// Reuses PairPeriPMB's coefficients, init_one and single(); replaces compute() and the neighbour
// request. The bond arithmetic is in fastpair/ (no LAMMPS headers); this class is the glue:
// keywords, the choice of path, the caches' layout from LAMMPS' atoms and bond arrays. See
// doc/pair_peri_pmb_fast.md for the design and its exactness argument.
#ifndef PERICRACK_PAIR_PERI_PMB_FAST_H
#define PERICRACK_PAIR_PERI_PMB_FAST_H

#include "pair_peri_pmb.h"
#include "fastpair/bond_cache.h"
#include "fastpair/grid_kernel.h"
#include "fastpair/grid_layout.h"
#include "host/peri_bonds.h"

#include <cstdint>
#include <string>
#include <vector>

namespace LAMMPS_NS {

class PairPeriPMBFast : public PairPeriPMB {
 public:
  PairPeriPMBFast(class LAMMPS *);
  ~PairPeriPMBFast() override;
  void compute(int, int) override;
  void settings(int, char **) override;
  void coeff(int, char **) override;
  void write_restart(FILE *) override;
  void read_restart(FILE *) override;
  void init_style() override;
  void init_list(int id, class NeighList *ptr) override
  {
    if (pericrack::keep_list(id)) list = ptr;
  }
  double memory_usage() override;

  // for tests and the log: how often the cache was rebuilt, and its size
  bigint cache_builds() const { return nbuilds_; }

 private:
  void rebuild_cache();
  bool cache_pass(bool assume_symmetric);
  void rebuild_contacts();
  void classify_contacts();
  int find_candidate(int i, int j) const;
  void contact_forces(int eflag);
  void grid_copy_in();
  // this step's lattice-grid kernel is the mixed one (the copy-in and the kernel must agree): a
  // step that sums energy or virial takes the double kernel, whose energy is peri/pmb's
  bool mixed_step() const { return precision_ == PREC_MIXED && !evflag; }
  bool cache_stale() const;
  template <bool PERIODIC> void bond_forces(int eflag);
  template <bool EV> void bond_forces_uniform(int eflag);
  bool build_grid();
  bool grid_update();
  bool grid_place_atoms();
  int grid_scan_atom(int i, bool fill);
  void release_grid();
  void bond_forces_grid(int eflag);
  void grid_tally_scalar(int eflag);

  // pair_style keywords (settings): path, precision, and diagnostics
  enum Path { PATH_AUTO = 0, PATH_GRID, PATH_CACHE, PATH_GENERIC };
  enum Precision { PREC_DOUBLE = 0, PREC_MIXED };
  int path_ = PATH_AUTO;
  int precision_ = PREC_DOUBLE;
  bool timing_ = false;        // 'timing yes': cache builds and time per part in the log
  int block_ = 4096;           // lattice grid: sites per block
  void log_path();
  bool warned_fallback_ = false;    // path auto: warned that the grid did not fit here

  pericrack::PeriBonds bonds_;
  double lc_ = 0.0;
  bool short_list_ = false;    // neighbour list cut at the contact range (uniform vfrac only)
  bool trim_contacts_ = false; // ... which the host cannot cut: copied out of the full one
  bool uniform_ok_ = false;    // one type and one vfrac: the lean path
  bool prefetch_ = true;       // prefetch later atoms' bond rows ('prefetch no': off)

  // the bond cache (when the lattice grid below does not apply): fastpair/bond_cache.h
  pericrack::fastpair::BondCache cache_;
  // Lattice path (uniform case on a regular lattice, AVX-512): sites of a box grid around the
  // local and ghost atoms, thinnest extent fastest; bonds as (direction, site of the lower end)
  // slots, so that a step runs over contiguous arrays without gathers. See doc/pair_peri_pmb_fast.md.
  bool grid_ok_ = false;          // the current cache is the grid one
  bool grid_allowed_ = false;     // init_style: uniform, not periodic, AVX-512, path auto or grid
  bool grid_gather_ = false;      // 'lookup gather': classes by gathers even when permutes would do
  int grid_maxcls_ = 64;          // 'classes N': most r0 classes per direction (0: no grid)
  int gn_ = 0;                    // grid sites
  std::vector<int> g_of_;         // site of each local and ghost atom
  std::vector<int> atom_of_;      // atom on each site, -1 none
  pericrack::fastpair::GridDirections dirs_;    // bond directions, their offsets and r0 tables
  long gstride_[3] = {0, 0, 0};   // site strides of the lattice axes
  int gR_ = -1;                   // largest lattice offset of a bond in each axis
  int glo_[3] = {0, 0, 0};        // lattice coordinates of site 0, relative to gxref_
  int gext_[3] = {0, 0, 0};       // grid extent along each axis
  int gtop_[3] = {0, 0, 0};       // highest lattice coordinate of any atom (all ranks)
  double gxref_[3] = {0, 0, 0};   // reference position of lattice coordinate 0 (all ranks)
  std::vector<int> glat_;         // lattice coordinates of each local and ghost atom
  std::vector<tagint> gtag_;      // per site: ID of the atom on it when last seen
  int g_nlocal_ = -1;
  long ghalves_ = 0;              // bond halves in the slots (intact partner entries)
  std::vector<uint8_t> gslot_;    // per direction and site: r0 class (bits 0-5), which ends are local
  // per site, on cache lines (fastpair/grid_kernel.h): mixed precision's, and those refilled each step
  pericrack::fastpair::site_vector<float> gthr_hi_, gthr_lo_, gsmin_;
  pericrack::fastpair::site_vector<double> gx_, gy_, gz_, gs0_, gfx_, gfy_, gfz_, gsm_;
  std::vector<long> gbreaks_;     // slots that broke this step: direction * sites + site
  bool g_uniform_ = false;        // this step's thresholds are all g_s0_first_ (grid_copy_in)
  double g_s0_first_ = 0.0;
  // contact candidates, from the neighbour list at each re-neighbouring (only the close pairs where
  // the list is the full-horizon one): per list entry its range in cj_; per pair j as the list
  // has it and the squared distance it must come below to be in contact (pmb::contact_reach_rsq)
  std::vector<int> coff_, cj_;
  std::vector<float> creach_;
  // on the lattice grid (classify_contacts): the site offsets whose candidates are found each step
  // from the site arrays and the largest reach among them; the other candidates (list entry and
  // candidate index); the list entry of each atom; this step's candidates within their reach
  bool cgrid_ = false;
  std::vector<int> cnear_, cfar_ii_, cfar_k_, ii_of_, csites_, chits_;
  std::vector<double> cnear_reach_;

  // state the cache was built for
  bool have_cache_ = false;
  int c_nlocal_ = -1, c_nghost_ = -1;
  pericrack::BondRows c_rows_;
  bool c_built_ = false;
  bigint nbuilds_ = 0, nasym_ = 0;
  double time_[4];    // cache, contact, bonds, of these the lattice-grid kernels (seconds, this rank)
  bigint ncontacts_ = 0;           // contact forces applied (pairs closer than their contact distance)
  bigint nsteps_[3] = {0, 0, 0};    // lattice-grid steps in double, in mixed, and in double with one threshold

  // per-atom scratch of the bond kernel
  std::vector<int> kj_, ks_, kt_;
  std::vector<double> kdx_, kdy_, kdz_, kr0_, kst_, kfi_, kfj_, kdr_, kri_, krj_, kvj_, kK_, kD_;
  std::vector<double> ktab_k_, ktab_d_, ktab_s00_, ktab_a_;
  // the breaking rule of this step (compute): per-atom thresholds of the lean paths and the
  // s00, alpha they track with; the generic path's minimum stretch under the newer hosts' rule
  std::vector<double> thr_, smin_new_;
  const double *thr_ptr_ = nullptr;
  double tr_s00_ = 0.0, tr_alpha_ = 0.0;
};

}    // namespace LAMMPS_NS

#endif
