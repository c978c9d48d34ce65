// The lattice-grid kernels alone (fastpair/grid_kernel.h), double, mixed and single precision, on a
// synthetic grid the size of the full Kalthoff-Winkler plate at 1 mm on one of 2 ranks
// (101 x 101 x 9 sites, all 61 directions of a 3.015-spacing horizon, every slot filled, small
// random displacements, nothing breaks): median of repeats per kernel and block size, interleaved;
// the double kernel also with one threshold for all sites (not loaded per bond), and so with the
// energy and virial sums of a thermo step;
// the per-site arrays as the pair style keeps them (site_vector: on cache lines, each at another
// place in its 4 KiB page), one element off (unaligned), and all at one place in their pages
// (unstaggered); and the double kernel looking r0 up by gathers, as it does in a block whose table
// of a direction holds more than 32 lengths.
//
//     build/bench_grid_kernel [repeats [NX NY NZ]]
#include "fastpair/grid_kernel.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <vector>

using namespace pericrack::fastpair;

int main(int argc, char **argv)
{
  if (!grid_kernels_available()) {
    std::printf("the lattice-grid kernels need AVX-512 (F, VL): nothing to measure\n");
    return 0;
  }
  const int repeats = argc > 1 ? std::max(1, std::atoi(argv[1])) : 9;
  // the grid: one rank's share of the full plate at 1 mm, or NX NY NZ sites (at 0.5 mm: 211 201 18)
  const int n[3] = {argc > 4 ? std::atoi(argv[2]) : 101, argc > 4 ? std::atoi(argv[3]) : 101,
                    argc > 4 ? std::atoi(argv[4]) : 9};
  const double lc = 1e-3;
  const int gn = n[0] * n[1] * n[2], np = gn + G_PAD;
  std::vector<int> goff, ncls;
  std::vector<double> xi;
  for (int a = -3; a <= 3; a++)
    for (int b = -3; b <= 3; b++)
      for (int c = -3; c <= 3; c++) {
        const int o = (a * n[1] + b) * n[2] + c;
        if (a * a + b * b + c * c > 9 || o <= 0) continue;
        goff.push_back(o);
        ncls.push_back(1);
        for (int v : {a, b, c}) xi.push_back(-v * lc);
      }
  const int nd = static_cast<int>(goff.size());
  std::vector<uint8_t> slot(static_cast<size_t>(nd) * gn + G_PAD, 0);
  std::vector<double> tab(static_cast<size_t>(nd) * 2 * G_NCLS, 1.0);
  for (int d = 0; d < nd; d++) {
    tab[2 * G_NCLS * d] = std::sqrt(xi[3 * d] * xi[3 * d] + xi[3 * d + 1] * xi[3 * d + 1] + xi[3 * d + 2] * xi[3 * d + 2]);
    tab[2 * G_NCLS * d + G_NCLS] = 1e8;
    for (int g = 0; g + goff[d] < gn; g++) slot[static_cast<size_t>(d) * gn + g] = G_LO | G_HI;
  }
  site_vector<double> x(np + 8), y(np + 8), z(np + 8), s0(np + 8, 1e30), fx(np + 8), fy(np + 8), fz(np + 8), sm(np + 8);
  site_vector<float> smin(np + 16), hi(np + 16, 1e30f), lo(np + 16, 0.0f);
  // the single kernel's displacements from the sites and its force sums
  site_vector<float> ux(np + 16), uy(np + 16), uz(np + 16), fxs(np + 16), fys(np + 16), fzs(np + 16);
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < n[0]; i++)
    for (int j = 0; j < n[1]; j++)
      for (int k = 0; k < n[2]; k++) {
        const int g = (i * n[1] + j) * n[2] + k;
        x[g] = i * lc + 1e-6 * u(rng);
        y[g] = j * lc + 1e-6 * u(rng);
        z[g] = k * lc + 1e-6 * u(rng);
        ux[g] = static_cast<float>(x[g] - i * lc);
        uy[g] = static_cast<float>(y[g] - j * lc);
        uz[g] = static_cast<float>(z[g] - k * lc);
      }
  GridArgs a;
  a.gn = gn, a.ndir = nd, a.goff = goff.data(), a.ncls = ncls.data(), a.slot = slot.data(), a.tab = tab.data();
  a.xi_d = xi.data();
  a.ux = ux.data(), a.uy = uy.data(), a.uz = uz.data(), a.fxs = fxs.data(), a.fys = fys.data(), a.fzs = fzs.data();
  // the unstaggered arrays: copies of the inputs (and outputs) in one block each for the doubles
  // and the floats, 4 KiB apart times a whole number
  const size_t stride = (static_cast<size_t>(np + 8) + 511) / 512 * 512;
  site_vector<double> dpool(8 * stride + 512);
  site_vector<float> fpool(3 * 2 * stride + 1024);
  double *const dbase = dpool.data() + (512 - (reinterpret_cast<uintptr_t>(dpool.data()) % 4096) / 8) % 512;
  float *const fbase = fpool.data() + (1024 - (reinterpret_cast<uintptr_t>(fpool.data()) % 4096) / 4) % 1024;
  {
    int k = 0;
    for (auto *v : {&x, &y, &z, &s0, &fx, &fy, &fz, &sm}) std::copy(v->begin(), v->end(), dbase + k++ * stride);
    k = 0;
    for (auto *v : {&smin, &hi, &lo}) std::copy(v->begin(), v->end(), fbase + k++ * 2 * stride);
  }
  int shifted = 0;
  // shift 0: the site_vectors (as the pair style keeps them); 1: one element off them (the inputs
  // move along); 2: the unstaggered copies
  auto place = [&](int shift) {
    if (shift == 2) {
      double *d[8];
      float *f[3];
      for (int k = 0; k < 8; k++) d[k] = dbase + k * stride;
      for (int k = 0; k < 3; k++) f[k] = fbase + k * 2 * stride;
      a.x = d[0], a.y = d[1], a.z = d[2], a.s0 = d[3], a.fx = d[4], a.fy = d[5], a.fz = d[6], a.smax = d[7];
      a.smin = f[0], a.thr_hi = f[1], a.thr_lo = f[2];
      return;
    }
    if (shift > shifted)
      for (auto *v : {&x, &y, &z, &s0}) std::copy_backward(v->begin(), v->end() - 1, v->end());
    else if (shift < shifted)
      for (auto *v : {&x, &y, &z, &s0}) std::copy(v->begin() + 1, v->end(), v->begin());
    shifted = shift;
    a.x = x.data() + shift, a.y = y.data() + shift, a.z = z.data() + shift, a.s0 = s0.data() + shift;
    a.fx = fx.data() + shift, a.fy = fy.data() + shift, a.fz = fz.data() + shift, a.smax = sm.data() + shift;
    a.smin = smin.data() + shift, a.thr_hi = hi.data() + shift, a.thr_lo = lo.data() + shift;
  };
  place(0);
  // uniform: one threshold for all sites (GridArgs::s0_uniform, as with alpha = 0)
  struct Case {
    const char *name;
    int kernel;    // 0 double, 1 mixed, 2 single
    int block, shift;
    bool uniform;
    bool ev = false;    // the energy and virial sums (a thermo step's double kernel)
    bool gather = false;    // r0 looked up by gathers (as where a table has more than 32 values)
  };
  const Case cases[] = {{"double, unblocked", 0, 1 << 24, 0}, {"double, block 4096", 0, 4096, 0},
                        {"double, block 2048", 0, 2048, 0}, {"double, block 1024", 0, 1024, 0},
                        {"double, block 512", 0, 512, 0},
                        {"double, block 4096, one threshold", 0, 4096, 0, true},
                        {"double, block 4096, one threshold, energy and virial", 0, 4096, 0, true, true},
                        {"double, block 4096, unaligned", 0, 4096, 1},
                        {"double, block 4096, unstaggered", 0, 4096, 2},
                        {"double, block 4096, lookup gather", 0, 4096, 0, false, false, true},
                        {"mixed, unblocked", 1, 1 << 24, 0}, {"mixed, block 4096", 1, 4096, 0},
                        {"mixed, block 4096, unaligned", 1, 4096, 1},
                        {"mixed, block 4096, unstaggered", 1, 4096, 2},
                        {"single, unblocked", 2, 1 << 24, 0}, {"single, block 4096", 2, 4096, 0},
                        {"single, block 2048", 2, 2048, 0}, {"single, block 1024", 2, 1024, 0},
                        {"single, block 512", 2, 512, 0}, {"single, block 256", 2, 256, 0},
                        {"mixed, block 4096, one threshold", 1, 4096, 0, true},
                        {"single, block 4096, one threshold", 2, 4096, 0, true}};
  const int nc = sizeof cases / sizeof cases[0];
  std::vector<std::vector<double>> t(nc);
  std::vector<long> breaks;
  for (int r = 0; r < repeats; r++)
    for (int c = 0; c < nc; c++) {
      a.block = cases[c].block;
      a.s0_uniform = cases[c].uniform;
      a.eng = a.vir = cases[c].ev;
      a.gather = cases[c].gather;
      a.s0_value = 1e30;    // the threshold of every site (s0 above)
      place(cases[c].shift);
      const auto t0 = std::chrono::steady_clock::now();
      (cases[c].kernel == 2 ? grid_forces_single : cases[c].kernel == 1 ? grid_forces_mixed : grid_forces_double)(a, breaks);
      t[c].push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
  std::printf("%d sites x %d directions, %ld slots; median of %d interleaved repeats\n", gn, nd,
              static_cast<long>(nd) * gn, repeats);
  std::printf("| kernel | ms per pass | ns per slot | vs double, unblocked |\n|---|---|---|---|\n");
  double base = 0.0;
  for (int c = 0; c < nc; c++) {
    std::sort(t[c].begin(), t[c].end());
    const double m = t[c][t[c].size() / 2];
    if (c == 0) base = m;
    std::printf("| %s | %.2f | %.2f | %.2fx |\n", cases[c].name, 1e3 * m, 1e9 * m / (static_cast<double>(nd) * gn),
                base / m);
  }
  return breaks.empty() ? 0 : 1;
}
