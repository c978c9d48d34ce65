// The layout of the lattice-grid path of pair_style peri/pmb/fast: lattice coordinates of
// reference positions, the box grid of sites over them, and the bond directions with their tables
// of exact r0 values. No LAMMPS headers (tests/unit/test_fastpair.cpp); the pair style places its
// local and ghost atoms and their partner rows with these.
#ifndef PERICRACK_FASTPAIR_GRID_LAYOUT_H
#define PERICRACK_FASTPAIR_GRID_LAYOUT_H

#include "fastpair/grid_kernel.h"

#include <cstddef>
#include <cstdint>
#include <vector>

namespace pericrack {
namespace fastpair {

// Lattice coordinates of the reference position x0 relative to xref, spacing lc; false when x0 is
// not within 1e-6 lc of a lattice point (or absurdly far).
bool lattice_coords(const double *x0, const double *xref, double lc, int *l);

// A box of sites over lattice coordinates: site of l = sum_c (l[c] - lo[c]) * stride[c], the
// thinnest extent fastest in memory (order: the axes from the fastest to the slowest).
struct GridShape {
  int lo[3] = {0, 0, 0}, ext[3] = {0, 0, 0};
  long stride[3] = {0, 0, 0};
  int order[3] = {0, 1, 2};
  double sites = 0.0;
};
// the box over the coordinates lo..hi of the atoms, widened by margin on each side but kept
// within 0..top (the whole system's extent)
GridShape grid_shape(const int *lo, const int *hi, const int *top, int margin);

// Bond directions on a grid: a lattice offset and its negative are one direction, oriented so
// that the site offset of the upper end is positive. Per direction its site offset and its
// reference vector (x0 of the lower end minus x0 of the upper). The exact r0 values (bit patterns)
// are kept per direction and block of sites (the block of a bond's lower end, as the kernels
// take the sites): a table of up to G_NCLS r0 values followed by as many stiffness factors, each
// given with its r0 when the class is made. Per block, few bit patterns occur (the rounding of the
// positions varies across a large plate, not within a block), so that the kernels can look them up
// in registers (at most 32) instead of by gathers.
class GridDirections {
 public:
  // forget all directions; bonds reach at most R lattice spacings per axis; tables per block of
  // `block` sites of a grid of `sites` sites
  void reset(int R, const long *stride, double lc, long sites, int block);
  // forget the r0 classes of every direction and block (the directions stay)
  void clear_classes();
  int size() const { return static_cast<int>(off_.size()); }
  int blocks() const { return nblk_; }
  int block() const { return block_; }
  // The direction of the bond from lattice coordinates li to lj, added if new (added = true):
  // -1 when an axis differs by more than R or both are one site. lower: li is the lower end.
  int find(const int *li, const int *lj, bool &lower, bool &added);
  // the class of r0 in direction d for a bond whose lower end is site g (its index in the table of
  // g's block), added with stiffness factor ks if new; -1 when that table already holds maxcls
  // values
  int r0_class(int d, long g, double r0, double ks, int maxcls);

  const int *offsets() const { return off_.data(); }
  int offset(int d) const { return off_[d]; }
  // per direction and block (index d * blocks() + block): classes in use
  const int *classes() const { return ncls_.data(); }
  int most_classes() const;
  const double *xi() const { return xi_.data(); }
  // per direction and block, 2 * G_NCLS values: r0 of each class, then its stiffness factor
  const double *table(int d, long g) const { return &tab_[tab_index(d, g)]; }
  const double *tables() const { return tab_.data(); }
  size_t bytes() const;
  void release();

 private:
  size_t tab_index(int d, long g) const
  {
    return 2 * static_cast<size_t>(G_NCLS) * (static_cast<size_t>(d) * nblk_ + static_cast<size_t>(g / block_));
  }
  int R_ = -1, W_ = 0, nblk_ = 1, block_ = 1;
  long stride_[3] = {0, 0, 0};
  double lc_ = 0.0;
  std::vector<int> off_, ncls_, map_;    // map_: packed lattice offset -> direction, -1 none
  std::vector<double> xi_, tab_;
  std::vector<uint64_t> keys_;           // per direction and block: open-addressed table of r0 bit patterns
  std::vector<uint8_t> kcls_;            // ... and their classes
};

}    // namespace fastpair
}    // namespace pericrack

#endif
