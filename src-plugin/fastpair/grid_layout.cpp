#include "fastpair/grid_layout.h"

#include "fastpair/grid_kernel.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>

namespace pericrack {
namespace fastpair {

namespace {
constexpr int HASH = 128;    // per direction and block: slots of the r0 table (at most G_NCLS used)
}

bool lattice_coords(const double *x0, const double *xref, double lc, int *l)
{
  for (int c = 0; c < 3; c++) {
    const double u = (x0[c] - xref[c]) / lc;
    const double r = std::nearbyint(u);
    if (!(std::fabs(u - r) <= 1e-6) || std::fabs(r) > 1e8) return false;
    l[c] = static_cast<int>(r);
  }
  return true;
}

GridShape grid_shape(const int *lo, const int *hi, const int *top, int margin)
{
  GridShape s;
  int ord[3] = {0, 1, 2};
  for (int c = 0; c < 3; c++) {
    s.lo[c] = std::max(0, lo[c] - margin);
    s.ext[c] = std::min(top[c], hi[c] + margin) - s.lo[c] + 1;
  }
  std::sort(ord, ord + 3, [&](int p, int q) { return s.ext[p] < s.ext[q]; });
  s.stride[ord[0]] = 1;
  s.stride[ord[1]] = s.ext[ord[0]];
  s.stride[ord[2]] = static_cast<long>(s.ext[ord[0]]) * s.ext[ord[1]];
  s.sites = static_cast<double>(s.stride[ord[2]]) * s.ext[ord[2]];
  std::copy(ord, ord + 3, s.order);
  return s;
}

void GridDirections::reset(int R, const long *stride, double lc, long sites, int block)
{
  R_ = R;
  W_ = 2 * R + 1;
  std::copy(stride, stride + 3, stride_);
  lc_ = lc;
  block_ = std::max(1, block);
  nblk_ = static_cast<int>(std::max(1L, (sites + block_ - 1) / block_));
  off_.clear();
  ncls_.clear();
  xi_.clear();
  tab_.clear();
  keys_.clear();
  kcls_.clear();
  map_.assign(static_cast<size_t>(W_) * W_ * W_, -1);
}

void GridDirections::clear_classes()
{
  std::fill(ncls_.begin(), ncls_.end(), 0);
  std::fill(keys_.begin(), keys_.end(), 0);
}

int GridDirections::find(const int *li, const int *lj, bool &lower, bool &added)
{
  added = false;
  int dl[3];
  long o = 0;
  for (int c = 0; c < 3; c++) {
    dl[c] = lj[c] - li[c];
    if (std::abs(dl[c]) > R_) return -1;
    o += dl[c] * stride_[c];
  }
  if (o == 0) return -1;
  const int sgn = o > 0 ? 1 : -1;
  lower = o > 0;
  const int key = ((sgn * dl[0] + R_) * W_ + (sgn * dl[1] + R_)) * W_ + (sgn * dl[2] + R_);
  int d = map_[key];
  if (d >= 0) return d;
  d = map_[key] = size();
  off_.push_back(static_cast<int>(std::labs(o)));
  for (int c = 0; c < 3; c++) xi_.push_back(-sgn * dl[c] * lc_);    // x0_lo - x0_hi
  tab_.resize(tab_.size() + 2 * G_NCLS * static_cast<size_t>(nblk_), 1.0);
  keys_.resize(keys_.size() + HASH * static_cast<size_t>(nblk_), 0);
  kcls_.resize(kcls_.size() + HASH * static_cast<size_t>(nblk_), 0);
  ncls_.resize(ncls_.size() + nblk_, 0);
  added = true;
  return d;
}

int GridDirections::r0_class(int d, long g, double r0, double ks, int maxcls)
{
  uint64_t bits;
  std::memcpy(&bits, &r0, sizeof bits);
  const size_t tb = static_cast<size_t>(d) * nblk_ + static_cast<size_t>(g / block_);
  uint64_t *keys = &keys_[tb * HASH];
  uint8_t *kcls = &kcls_[tb * HASH];
  unsigned h = static_cast<unsigned>((bits * 0x9E3779B97F4A7C15ULL) >> 57);
  while (keys[h] != 0 && keys[h] != bits) h = (h + 1) & (HASH - 1);
  if (keys[h] == 0) {
    int &n = ncls_[tb];
    if (n >= std::min(maxcls, G_NCLS)) return -1;
    double *t = &tab_[2 * G_NCLS * tb];
    t[n] = r0;
    t[G_NCLS + n] = ks;
    keys[h] = bits;    // r0 > 0: never the empty mark 0
    kcls[h] = static_cast<uint8_t>(n++);
  }
  return kcls[h];
}

int GridDirections::most_classes() const
{
  return ncls_.empty() ? 0 : *std::max_element(ncls_.begin(), ncls_.end());
}

size_t GridDirections::bytes() const
{
  return (off_.capacity() + ncls_.capacity() + map_.capacity()) * sizeof(int) +
      (xi_.capacity() + tab_.capacity()) * sizeof(double) + keys_.capacity() * sizeof(uint64_t) + kcls_.capacity();
}

void GridDirections::release()
{
  R_ = -1;
  nblk_ = block_ = 1;
  for (auto *v : {&off_, &ncls_, &map_}) std::vector<int>().swap(*v);
  for (auto *v : {&xi_, &tab_}) std::vector<double>().swap(*v);
  std::vector<uint64_t>().swap(keys_);
  std::vector<uint8_t>().swap(kcls_);
}

}    // namespace fastpair
}    // namespace pericrack
