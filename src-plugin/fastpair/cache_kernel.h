// The bond-cache kernels of pair_style peri/pmb/fast: the PMB bonds of one atom, gathered by the
// pair style into contiguous arrays, evaluated in peri/pmb's arithmetic (pmb/pmb.h) so
// that they vectorise and round exactly like the stock pair (built without FMA contraction).
// No LAMMPS headers: unit-tested in tests/unit/test_fastpair.cpp.
#ifndef PERICRACK_FASTPAIR_CACHE_KERNEL_H
#define PERICRACK_FASTPAIR_CACHE_KERNEL_H

namespace pericrack {
namespace fastpair {

// The n bonds of atom i (any types and volumes): bond vectors dx, dy, dz (x_i - x_j), reference
// lengths r0, volumes vfj of the other ends, per-bond micromodulus kk and horizon delta (when
// one_type: the scalars k1, delta1 instead). Out per bond: stretch, extension dr, force densities
// rki = c V_j lambda s and rkj = c V_i lambda s, and the force factors -(rki / r), -(rkj / r).
struct CacheBonds {
  int n = 0;
  const double *dx = nullptr, *dy = nullptr, *dz = nullptr, *r0 = nullptr, *vfj = nullptr;
  const double *kk = nullptr, *delta = nullptr;
  double k1 = 0.0, delta1 = 0.0, vfi = 0.0, half_lc = 0.0;
  double *stretch = nullptr, *dr = nullptr, *rki = nullptr, *rkj = nullptr, *fi = nullptr, *fj = nullptr;
};
void cache_bonds(const CacheBonds &b, bool one_type);

// One type and one volume for all atoms (the common case): kspring * vfrac is the same number kv
// for every bond, so both halves get the same force factor fb. Over all n bonds, broken or not
// (the caller skips broken ones), so that it vectorises without compaction. Out: fb, stretch,
// rk (for the energy) and dr.
void cache_bonds_uniform(int n, const double *dx, const double *dy, const double *dz, const double *r0,
                         double kv, double delta, double half_lc, double *fb, double *stretch, double *rk,
                         double *dr);

}    // namespace fastpair
}    // namespace pericrack

#endif
