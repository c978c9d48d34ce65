// The lattice-grid path of pair_style peri/pmb/fast (uniform case on a regular lattice, AVX-512):
// sites of a box grid around this rank's local and ghost atoms, thinnest extent fastest; bonds as
// (direction, site of the lower end) slots (fastpair/grid_layout.h), so that a step runs the
// kernels of fastpair/grid_kernel.h over contiguous arrays without gathers. This class builds and
// updates the grid from the atoms and the partner rows, copies each step's positions and
// thresholds in, and the forces, threshold statistic and breaks out. See docs/reference/pair_peri_pmb_fast.md.
#ifndef PERICRACK_FASTPAIR_GRID_PATH_H
#define PERICRACK_FASTPAIR_GRID_PATH_H

#include "fastpair/bond_path.h"
#include "fastpair/grid_kernel.h"
#include "fastpair/grid_layout.h"

#include <mpi.h>

#include <cstdint>
#include <vector>

namespace pericrack {
namespace fastpair {

class GridPath : public BondPath {
 public:
  struct Settings {
    bool gather = false;      // 'lookup gather': classes by gathers even when permutes would do
    int max_classes = G_NCLS; // 'classes N': most r0 classes per direction and block (0: no grid)
    int block = 4096;         // sites per block (of the kernels and of the r0 tables)
    bool single = false;      // 'precision single': the single kernel's site arrays are kept
  };
  // the bonds and coefficients of the pair (init_style)
  void configure(const PeriBonds &bonds, const PmbCoeffs &coeffs, double lc, const Settings &settings);
  // the lattice's common reference over all ranks: the lowest reference position in each axis and
  // the highest lattice coordinate (init_style; collective)
  void set_reference(const AtomView &a, MPI_Comm world);

  bool update(const AtomView &a) override;
  bool build(const AtomView &a) override;
  // this step's positions and thresholds into the site arrays (before the contact scan reads them)
  void copy_in(const AtomView &a, const ThresholdState &thr, GridKernel kernel);
  void forces(const AtomView &a, ThresholdState &thr, const Step &step) override;
  void release() override;
  double memory_bytes() const override;

  bool ok() const { return ok_; }    // the grid holds the current bonds

  // for the contact scan and the log
  int sites() const { return grid_.sites; }
  int directions() const { return slots_.dirs.size(); }
  int most_classes() const { return slots_.dirs.most_classes(); }
  int max_offset() const;                                        // largest site offset of a bond
  const int *site_of() const { return grid_.site_of.data(); }    // per local and ghost atom
  const int *atom_of() const { return grid_.atom_of.data(); }    // per site, -1 none
  const double *x() const { return site_.x.data(); }
  const double *y() const { return site_.y.data(); }
  const double *z() const { return site_.z.data(); }
  // Sites without an atom get positions so far apart (1e300 and more) that every squared distance
  // with them overflows to infinity (the contact scan then finds no pair with them).
  void park_empty_sites();

  // lattice-grid steps and the kernels' time
  struct Stats {
    double kernel_s = 0.0;                 // in the kernels (seconds, this rank)
    LAMMPS_NS::bigint double_steps = 0, mixed_steps = 0, single_steps = 0, one_threshold_steps = 0;
  };
  const Stats &stats() const { return stats_; }

 private:
  bool place_atoms(const AtomView &a);
  int scan_atom(const AtomView &a, int i, bool fill);
  double stiffness(const AtomView &a, double r0) const;
  void tally_scalar(const AtomView &a, const Step &step);

  PeriBonds bonds_;
  PmbCoeffs coeffs_;
  double lc_ = 0.0;
  Settings set_;
  bool ok_ = false;

  // the box grid of sites and the atoms on them
  struct Grid {
    int sites = 0;
    int reach = -1;                    // largest lattice offset of a bond in each axis
    long stride[3] = {0, 0, 0};        // site strides of the lattice axes
    int order[3] = {0, 1, 2};          // the axes from the fastest stride to the slowest
    int lo[3] = {0, 0, 0};             // lattice coordinates of site 0, relative to xref
    int ext[3] = {0, 0, 0};            // extent along each axis
    int top[3] = {0, 0, 0};            // highest lattice coordinate of any atom (all ranks)
    double xref[3] = {0, 0, 0};        // reference position of lattice coordinate 0 (all ranks)
    std::vector<int> site_of;          // site of each local and ghost atom
    std::vector<int> atom_of;          // atom on each site, -1 none
    std::vector<int> lattice;          // lattice coordinates of each local and ghost atom
    std::vector<LAMMPS_NS::tagint> tag_on_site;    // ID of the atom on each site when last seen
    int nlocal = -1;                   // local atoms at the last build or update
  } grid_;
  // the bonds as slots
  struct Slots {
    GridDirections dirs;               // bond directions, their offsets and r0 tables
    std::vector<uint8_t> slot;         // per direction and site: r0 class (bits 0-5), which ends are local
    long halves = 0;                   // bond halves in the slots (intact partner entries)
    std::vector<long> breaks;          // slots that broke this step: direction * sites + site
  } slots_;
  // per site, on cache lines (fastpair/grid_kernel.h): refilled each step, and accumulated
  struct SiteArrays {
    site_vector<double> x, y, z, s0;       // in: positions, thresholds (double kernel)
    site_vector<float> thr_hi, thr_lo;     // in: thresholds as float pairs (mixed, single kernels)
    site_vector<float> ux, uy, uz;         // in: displacements from the sites (single kernel)
    site_vector<double> fx, fy, fz;        // out: forces (double, mixed kernels)
    site_vector<float> fxs, fys, fzs;      // out: forces (single kernel)
    site_vector<double> smax;              // out: largest threshold candidate (double kernel)
    site_vector<float> smin;               // out: smallest stretch (mixed, single kernels)
    bool one_threshold = false;            // this step's thresholds are all `threshold` (copy_in)
    double threshold = 0.0;
  } site_;
  Stats stats_;
};

}    // namespace fastpair
}    // namespace pericrack

#endif
