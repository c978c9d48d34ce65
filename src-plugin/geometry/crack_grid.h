// Uniform-cell spatial index of cracks: for a bond start point it returns the few cracks that
// can cut a bond of length <= reach starting there, instead of all cracks.
#ifndef PERICRACK_CRACK_GRID_H
#define PERICRACK_CRACK_GRID_H

#include "geometry/crack_rect.h"

#include <vector>

namespace pericrack {

class CrackGrid {
 public:
  // Index the cracks for query points inside [lo, hi]; reach is the longest bond.
  // max_cells bounds the memory of the index.
  CrackGrid(const std::vector<CrackRect> &cracks, const Vec3 &lo, const Vec3 &hi, double reach,
            long max_cells = 1 << 20);

  // Indices of cracks whose box, grown by reach, overlaps the cell of p (empty outside [lo,hi]).
  void candidates(const Vec3 &p, const int *&first, int &count) const;
  long ncells() const { return static_cast<long>(start_.size()) - 1; }

 private:
  long cell_of(const Vec3 &p) const;
  Vec3 lo_;
  double h_[3];
  int nc_[3];
  std::vector<long> start_;    // CSR offsets per cell
  std::vector<int> items_;
};

}    // namespace pericrack

#endif
