#include "geometry/crack_grid.h"

#include <algorithm>
#include <cmath>

namespace pericrack {

CrackGrid::CrackGrid(const std::vector<CrackRect> &cracks, const Vec3 &lo, const Vec3 &hi,
                     double reach, long max_cells) :
    lo_(lo)
{
  // cells about one reach wide, fewer when that would exceed max_cells
  double ext[3], cell = std::max(reach, 1.0e-300);
  for (int k = 0; k < 3; k++) ext[k] = std::max(hi[k] - lo[k], 0.0);
  for (;;) {
    double n = 1.0;
    for (int k = 0; k < 3; k++) n *= std::floor(ext[k] / cell) + 1.0;
    if (n <= static_cast<double>(max_cells)) break;
    cell *= 1.26;
  }
  for (int k = 0; k < 3; k++) {
    nc_[k] = static_cast<int>(std::floor(ext[k] / cell)) + 1;
    h_[k] = cell;
  }
  const long total = static_cast<long>(nc_[0]) * nc_[1] * nc_[2];

  // two passes: count, then fill (compressed storage)
  std::vector<long> count(total + 1, 0);
  for (int pass = 0; pass < 2; pass++) {
    for (size_t c = 0; c < cracks.size(); c++) {
      const Vec3 a = cracks[c].lo(), b = cracks[c].hi();
      int i0[3], i1[3];
      bool empty = false;
      for (int k = 0; k < 3; k++) {
        const double l = (a[k] - reach - lo[k]) / h_[k], r = (b[k] + reach - lo[k]) / h_[k];
        if (r < 0.0 || l >= nc_[k]) empty = true;
        i0[k] = static_cast<int>(std::max(0.0, std::floor(l)));
        i1[k] = static_cast<int>(std::min(nc_[k] - 1.0, std::floor(r)));
      }
      if (empty) continue;
      for (int z = i0[2]; z <= i1[2]; z++)
        for (int y = i0[1]; y <= i1[1]; y++)
          for (int x = i0[0]; x <= i1[0]; x++) {
            const long cellid = (static_cast<long>(z) * nc_[1] + y) * nc_[0] + x;
            if (pass == 0) count[cellid + 1]++;
            else items_[start_[cellid] + count[cellid]++] = static_cast<int>(c);
          }
    }
    if (pass == 0) {
      for (long i = 0; i < total; i++) count[i + 1] += count[i];
      start_ = count;
      items_.assign(start_[total], 0);
      std::fill(count.begin(), count.end(), 0);
    }
  }
}

long CrackGrid::cell_of(const Vec3 &p) const
{
  int idx[3];
  for (int k = 0; k < 3; k++) {
    const double f = std::floor((p[k] - lo_[k]) / h_[k]);
    if (!(f >= 0.0 && f < nc_[k])) return -1;
    idx[k] = static_cast<int>(f);
  }
  return (static_cast<long>(idx[2]) * nc_[1] + idx[1]) * nc_[0] + idx[0];
}

void CrackGrid::candidates(const Vec3 &p, const int *&first, int &count) const
{
  const long c = cell_of(p);
  if (c < 0) {
    first = nullptr;
    count = 0;
    return;
  }
  first = items_.data() + start_[c];
  count = static_cast<int>(start_[c + 1] - start_[c]);
}

}    // namespace pericrack
