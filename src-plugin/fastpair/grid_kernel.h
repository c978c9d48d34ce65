// The lattice-grid kernels of pair_style peri/pmb/fast: the PMB bonds of a box grid of lattice
// sites, stored as slots (direction, site of the bond's lower end), evaluated over contiguous
// per-site arrays (AVX-512). No LAMMPS headers: the pair style fills the arrays from the atoms
// and applies the results; tests/unit/test_fastpair.cpp checks the kernels against a scalar
// evaluation of pmb/pmb.h on synthetic grids.
//
// A bond in direction d joins site g (lower end) and g + off[d] (upper end). Its slot byte holds
// the index of its r0 in the direction's table (bits 0-5) and which ends are local here (G_LO,
// G_HI); an empty slot (neither) is a bond that is not there or broken.
//
// Three precisions:
// - double: peri/pmb's arithmetic and order of operations per bond (sqrt, two divisions), so each
//   bond's force matches the stock pair's bit for bit; only the order of the per-site sums differs.
// - mixed: the bond in single precision, 16 lanes, from a cancellation-free stretch
//   s = (2 xi.eta + eta.eta + |xi|^2 - r0^2) / ((r + r0) r0), where xi is the direction's reference
//   vector and eta = (x_lo - x_hi) - xi the change of the bond vector, taken in double before it is
//   rounded: the stretch keeps single precision relative to itself (not to the bond length), also
//   for small strains and under large rigid motion. 1/r and 1/((r + r0) r0) from the hardware
//   approximations with one Newton step each. Forces are summed into double per-site arrays. A
//   bond breaks when its (single) stretch exceeds the (double) threshold of either end, compared
//   exactly (the threshold as a sum of two floats): the only rounding in the decision is the
//   stretch's own, which is unbiased (round to nearest).
// - single: as mixed, but each site's position is its displacement from the site's lattice
//   position, u = x - x_site (taken in double, rounded to single), so that eta = u_lo - u_hi in
//   single precision (the lattice positions of the two ends differ by xi); and each site's bond
//   forces are summed in single precision (one step's sum at one site), which the pair style adds
//   to the atom's double force. The rounding of u is the only new error: about 6e-8 |u| in eta,
//   i.e. an absolute error of the stretch of about 6e-8 |u| / r0 (1.8e-7 at |u| = 3 mm, r0 = 1 mm),
//   unbiased (round to nearest); the breaking decision is compared as in mixed. Where the energy
//   and virial are wanted (eng, vir) the single kernel sums them too: per bond in single
//   precision, per lane over a row of a block (one direction, at most `block` sites) in single,
//   over the rows in double. The mixed kernel has no sums: its steps that want them take the
//   double kernel.
#ifndef PERICRACK_FASTPAIR_GRID_KERNEL_H
#define PERICRACK_FASTPAIR_GRID_KERNEL_H

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <new>
#include <vector>

namespace pericrack {
namespace fastpair {

constexpr uint8_t G_LO = 0x40;     // slot flag: the lower end is local and evaluates this half
constexpr uint8_t G_HI = 0x80;     // slot flag: the upper end is local and evaluates this half
constexpr uint8_t G_CLS = 0x3F;    // slot bits: index of r0 in the direction's table
constexpr int G_NCLS = 64;         // r0 classes per direction, at most
constexpr int G_PAD = 16;          // per-site arrays and slot rows: readable this far past the end

// The per-site arrays, on cache-line (64-byte) boundaries: the vector loads and stores of the
// lower ends (sites 8k .. 8k + 7, 16k .. 16k + 15) then never straddle two lines. Measured with
// bench/bench_grid_kernel: 9 % off the double kernel's pass (docs/performance.md 4.5). And each
// allocation starts at the next of eight places 512 bytes apart in a 4 KiB page, so that the
// arrays' elements of one site (x[g], fx[g], ...) do not share the low 12 bits of their
// addresses, which this CPU compares to decide whether a load must wait for an earlier store
// (docs/performance.md 4.6).
template <class T> struct SiteAllocator {
  using value_type = T;
  SiteAllocator() = default;
  template <class U> SiteAllocator(const SiteAllocator<U> &) {}
  T *allocate(std::size_t n)
  {
    static std::atomic<unsigned> next{0};
    const std::size_t shift = 64 + 512 * (next++ % 8);    // >= 64: room for the block's address
    char *block = static_cast<char *>(::operator new(n * sizeof(T) + shift, std::align_val_t(4096)));
    std::memcpy(block + shift - sizeof block, &block, sizeof block);
    return reinterpret_cast<T *>(block + shift);
  }
  void deallocate(T *p, std::size_t)
  {
    char *block;
    std::memcpy(&block, reinterpret_cast<char *>(p) - sizeof block, sizeof block);
    ::operator delete(block, std::align_val_t(4096));
  }
  template <class U> bool operator==(const SiteAllocator<U> &) const { return true; }
  template <class U> bool operator!=(const SiteAllocator<U> &) const { return false; }
};
template <class T> using site_vector = std::vector<T, SiteAllocator<T>>;

struct GridArgs {
  int gn = 0;                      // sites
  int ndir = 0;                    // directions
  const int *goff = nullptr;       // per direction: site offset of the upper end (> 0)
  const uint8_t *slot = nullptr;   // ndir x gn slot bytes (+ G_PAD)
  // The r0 tables, per direction and block of tab_block sites (a bond's table is that of its lower
  // end's block; tab_block = 0: one table per direction), at index d * tab_blocks + block:
  // 2 * G_NCLS doubles, r0 of each class, then its stiffness factor ks = c V lambda(r0) (force
  // density per unit stretch), and (ncls) the classes in use (null: up to G_NCLS). tab_block is a
  // multiple of block, so that each of the kernels' blocks has one table per direction.
  const double *tab = nullptr;
  const int *ncls = nullptr;
  int tab_block = 0, tab_blocks = 1;
  const double *x = nullptr, *y = nullptr, *z = nullptr;    // per site: current position
  const double *s0 = nullptr;      // per site: breaking threshold of this step (double path)
  // every site's threshold is s0_value (one breaking rule for all, e.g. alpha = 0): the kernels
  // compare with it instead of loading the thresholds at both ends (same decisions)
  bool s0_uniform = false;
  double s0_value = 0.0;
  double *fx = nullptr, *fy = nullptr, *fz = nullptr;       // per site: force, accumulated
  // per site, accumulated: double path, the largest s00 - alpha * stretch over the intact bonds
  // (start at -inf); mixed and single paths, the smallest stretch (start at +inf)
  double *smax = nullptr;
  float *smin = nullptr;
  double s00 = 0.0, alpha = 0.0, vf = 0.0;
  bool eng = false, vir = false;   // double and single: global energy / virial sums wanted
  int block = 4096;                // sites per block (all directions of a block, then the next)
  bool gather = false;             // look r0 classes up by gathers even where permutes would do
  // (a direction's classes in a block are looked up by permutes of registers where they are at
  // most 32, else by gathers)
  // mixed and single paths: per direction its reference vector x0_lo - x0_hi (3 doubles), per site the
  // threshold split into two floats (s0 = hi + lo to 48 bits, split_threshold)
  const double *xi_d = nullptr;
  const float *thr_hi = nullptr, *thr_lo = nullptr;
  // single path only: per site the displacement from its lattice position, and the force,
  // accumulated in single precision (start at 0)
  const float *ux = nullptr, *uy = nullptr, *uz = nullptr;
  float *fxs = nullptr, *fys = nullptr, *fzs = nullptr;
  double esum = 0.0, vsum[6] = {0, 0, 0, 0, 0, 0};    // out (double and single)
};

// true where the kernels can run (x86-64 with AVX-512F and VL at run time)
bool grid_kernels_available();

// Evaluates every bond with a local end, adds its force at the local ends, tracks the threshold
// statistic (smax / smin) at the local ends, and appends to breaks (as d * gn + g) each bond
// whose stretch exceeds the smaller threshold of its two ends. The slots are not changed.
void grid_forces_double(GridArgs &a, std::vector<long> &breaks);
void grid_forces_mixed(GridArgs &a, std::vector<long> &breaks);
void grid_forces_single(GridArgs &a, std::vector<long> &breaks);

// Contact candidates along one lattice direction: appends to sites, in order, every site g below
// gn - off whose pair (g, g + off) has r^2 = dx * dx + dy * dy + dz * dz (dx = x[g] - x[g + off], in
// this order of operations) not at or above reach (NaN included). The pair style gives sites
// without an atom positions so far apart that no pair with them is returned, and checks each
// returned pair against its own candidate entry.
void grid_contact_sites(const double *x, const double *y, const double *z, int gn, int off, double reach,
                        std::vector<int> &sites);

// the per-site float pair of a double threshold: hi = nearest float, lo = nearest float of the rest
void split_threshold(double s, float &hi, float &lo);

}    // namespace fastpair
}    // namespace pericrack

#endif
