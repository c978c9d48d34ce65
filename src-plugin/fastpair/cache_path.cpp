#include "fastpair/cache_path.h"

#include "fastpair/cache_kernel.h"
#include "pmb/pmb.h"

#include "pair.h"

#include <algorithm>

using LAMMPS_NS::tagint;

namespace pericrack {
namespace fastpair {

namespace {

constexpr int PREFETCH_AHEAD = 4;

// The rows of a later atom: its cached slots start mid-row, where the hardware prefetcher has not
// yet caught on.
inline void prefetch_rows(const BondRows &rows, int i, int n)
{
  const char *pr = static_cast<const char *>(rows.length_address(i));
  for (int b = 0; b < n * static_cast<int>(sizeof(double)); b += 64) __builtin_prefetch(pr + b);
  const char *pp = static_cast<const char *>(rows.row_address(i));
  for (int b = 0; b < n * static_cast<int>(sizeof(tagint)); b += 64) __builtin_prefetch(pp + b);
}

}    // namespace

void CachePath::configure(const PeriBonds &bonds, const PmbCoeffs &coeffs, double lc, bool prefetch)
{
  bonds_ = bonds;
  coeffs_ = coeffs;
  lc_ = lc;
  prefetch_ = prefetch;
}

// almost always every local-local bond is intact on both sides or on neither; only if the check
// fails is the slower classification needed
bool CachePath::build(const AtomView &a)
{
  cache_.reordered = 0;
  if (!pass(a, true)) {
    nasym_++;
    pass(a, false);
  }
  return true;
}

// the partner rows into the bond cache (fastpair/bond_cache.h)
bool CachePath::pass(const AtomView &a, bool assume_symmetric)
{
  return build_bond_cache(a.nlocal, a.tag, bonds_.rows(), bonds_.max_row(), [&a](tagint t) { return a.map(t); },
                          assume_symmetric, cache_);
}

void CachePath::release_for(int nlocal)
{
  std::vector<int>().swap(cache_.ent);
  cache_.off.assign(nlocal + 1, 0);
}

void CachePath::reserve_scratch(int max_row)
{
  const int mp = std::max(1, max_row);
  for (auto *v : {&k_.entry, &k_.slot, &k_.type_pair}) v->resize(mp);
  for (auto *v : {&k_.dx, &k_.dy, &k_.dz, &k_.r0, &k_.stretch, &k_.fbond_i, &k_.fbond_j, &k_.dr, &k_.rk_i, &k_.rk_j,
                  &k_.vfrac_j, &k_.c, &k_.delta})
    v->resize(mp);
}

double CachePath::memory_bytes() const
{
  return (double) cache_.off.capacity() * sizeof(int) + (double) cache_.ent.capacity() * sizeof(int) +
      (double) k_.entry.capacity() * (3 * sizeof(int) + 13 * sizeof(double));
}

void CachePath::forces(const AtomView &a, ThresholdState &thr, const Step &step)
{
  // per type pair coefficients, flat
  const int ntypes = a.ntypes, nt1 = ntypes + 1;
  types_.nt1 = nt1;
  for (auto *v : {&types_.c, &types_.delta, &types_.s00, &types_.alpha}) v->resize(nt1 * nt1);
  for (int p = 1; p <= ntypes; p++)
    for (int q = 1; q <= ntypes; q++) {
      types_.c[p * nt1 + q] = coeffs_.kspring[p][q];
      types_.delta[p * nt1 + q] = coeffs_.cut[p][q];
      types_.s00[p * nt1 + q] = coeffs_.s00[p][q];
      types_.alpha[p * nt1 + q] = coeffs_.alpha[p][q];
    }
  if (step.periodic) general<true>(a, thr, step);
  else if (step.generic) general<false>(a, thr, step);
  else if (step.pair->evflag) uniform<true>(a, thr, step);
  else uniform<false>(a, thr, step);
}

template <bool PERIODIC> void CachePath::general(const AtomView &a, ThresholdState &thr, const Step &step)
{
  LAMMPS_NS::Pair &pair = *step.pair;
  // flat views of LAMMPS' contiguous per-atom arrays: one load less per access than x[j][0]
  const double *xb = a.x[0];
  double *fb = a.f[0];
  const double *vfrac = a.vfrac;
  const double *s0 = a.s0;
  const double *smin = a.smin;    // the minimum-stretch rule (newer hosts)
  double *smin_next = smin ? thr.smin_next.data() : nullptr;
  double *s0_next = thr.s0_next;
  const int *type = a.type;
  const tagint *tag = a.tag;
  const int nlocal = a.nlocal;
  const int nt1 = types_.nt1;
  const bool one = a.ntypes == 1;
  const BondRows rows = bonds_.rows();
  const double half_lc = 0.5 * lc_;
  const double *tk = types_.c.data(), *td = types_.delta.data();
  const double *ts00 = types_.s00.data(), *ta = types_.alpha.data();
  const double k1 = tk[nt1 + 1], d1 = td[nt1 + 1], s001 = ts00[nt1 + 1], a1 = ta[nt1 + 1];
  const int *bent = cache_.ent.data();

  int *kj = k_.entry.data(), *ks = k_.slot.data(), *kt = k_.type_pair.data();
  double *kdx = k_.dx.data(), *kdy = k_.dy.data(), *kdz = k_.dz.data(), *kr0 = k_.r0.data();
  double *kst = k_.stretch.data(), *kfi = k_.fbond_i.data(), *kfj = k_.fbond_j.data(), *kdr = k_.dr.data();
  double *kri = k_.rk_i.data(), *krj = k_.rk_j.data();
  double *kvj = k_.vfrac_j.data(), *kK = k_.c.data(), *kD = k_.delta.data();

  for (int i = 0; i < nlocal; i++) {
    const int e0 = cache_.off[i];
    if (e0 == cache_.off[i + 1]) continue;
    const double xi = xb[3 * i], yi = xb[3 * i + 1], zi = xb[3 * i + 2];
    const int itype = type[i];
    const tagint *prow = rows.tag_row(i);
    const double *r0row = rows.length_row(i);

    if (prefetch_ && i + PREFETCH_AHEAD < nlocal) {
      const int ia = i + PREFETCH_AHEAD;
      prefetch_rows(rows, ia, cache_.off[ia + 1] - cache_.off[ia]);
    }

    // gather the cached bonds of i still intact (its first slots, see build_bond_cache)
    int n = 0;
    const int nown = cache_.off[i + 1] - e0;
    const int *erow = bent + e0;
    for (int s = 0; s < nown; s++) {
      if (prow[s] == 0) continue;
      const int ent = erow[s];
      const int j = ent & JMASK;
      double dx = xi - xb[3 * j], dy = yi - xb[3 * j + 1], dz = zi - xb[3 * j + 2];
      if (PERIODIC) pericrack::minimum_image(step.domain, dx, dy, dz);
      kj[n] = ent;
      ks[n] = s;
      kdx[n] = dx;
      kdy[n] = dy;
      kdz[n] = dz;
      kr0[n] = r0row[s];
      kvj[n] = vfrac[j];
      if (!one) {
        kt[n] = itype * nt1 + type[j];
        kK[n] = tk[kt[n]];
        kD[n] = td[kt[n]];
      }
      n++;
    }
    if (n == 0) continue;

    const CacheBonds cb{n, kdx, kdy, kdz, kr0, kvj, kK, kD, k1, d1, vfrac[i], half_lc, kst, kdr, kri, krj, kfi, kfj};
    cache_bonds(cb, one);

    // apply, break, and accumulate the threshold statistic
    double fx = 0.0, fy = 0.0, fz = 0.0, s0_next_i = s0_next[i];
    double smin_next_i = smin ? smin_next[i] : 0.0;
    const double s0_now_i = s0[i];
    for (int k = 0; k < n; k++) {
      const int j = kj[k] & JMASK;
      const bool both = kj[k] & BOTH;
      const double fbi = kfi[k];
      fx += kdx[k] * fbi;
      fy += kdy[k] * fbi;
      fz += kdz[k] * fbi;
      const double stretch = kst[k];
      const double cand = pmb::threshold_candidate(one ? s001 : ts00[kt[k]], one ? a1 : ta[kt[k]], stretch);
      s0_next_i = std::max(s0_next_i, cand);
      if (both) {
        const double fbj = kfj[k];
        fb[3 * j] -= kdx[k] * fbj;
        fb[3 * j + 1] -= kdy[k] * fbj;
        fb[3 * j + 2] -= kdz[k] * fbj;
        s0_next[j] = std::max(s0_next[j], cand);
        if (smin) smin_next[j] = std::min(smin_next[j], stretch);
      }
      if (smin) smin_next_i = std::min(smin_next_i, stretch);
      if (pair.evflag) {
        // tallied as peri/pmb does for each half: newton off, I-I, factor 1/2
        const double ei = step.eflag ? pmb::bond_energy(kri[k], kdr[k]) : 0.0;
        pair.ev_tally(i, i, nlocal, 0, 0.5 * ei, 0.0, 0.5 * fbi * vfrac[i], kdx[k], kdy[k], kdz[k]);
        if (both) {
          const double ej = step.eflag ? pmb::bond_energy(krj[k], kdr[k]) : 0.0;
          pair.ev_tally(j, j, nlocal, 0, 0.5 * ej, 0.0, 0.5 * kfj[k] * vfrac[j], kdx[k], kdy[k], kdz[k]);
        }
      }
      // the state of the previous step at both ends, by the host's rule
      const bool brk = smin ? pmb::breaks_smin(stretch, one ? s001 : ts00[kt[k]], one ? a1 : ta[kt[k]], smin[i], smin[j])
                            : pmb::breaks_min_s0(stretch, s0_now_i, s0[j]);
      if (brk) {
        rows.break_entry(i, ks[k]);
        if (both) rows.break_reverse(j, tag[i]);
      }
    }
    fb[3 * i] += fx;
    fb[3 * i + 1] += fy;
    fb[3 * i + 2] += fz;
    s0_next[i] = s0_next_i;
    if (smin) smin_next[i] = smin_next_i;
  }
}

// the common case: one type, one vfrac, no periodic images (cache_bonds_uniform)
template <bool EV> void CachePath::uniform(const AtomView &a, ThresholdState &thr, const Step &step)
{
  LAMMPS_NS::Pair &pair = *step.pair;
  const int nlocal = a.nlocal;
  if (nlocal == 0) return;
  const int nt1 = types_.nt1;
  const double *xb = a.x[0];
  double *fb = a.f[0];
  const double *s0 = thr.s0_now;    // the breaking thresholds (ThresholdState)
  double *s0_next = thr.s0_next;
  const tagint *tag = a.tag;
  const BondRows rows = bonds_.rows();
  const double kv = coeffs_.kspring[1][1] * a.vfrac[0];    // = kspring * vfrac[j] for every j
  const double delta = types_.delta[nt1 + 1], s001 = thr.s00, a1 = thr.alpha;
  const double half_lc = 0.5 * lc_;
  const bool alpha0 = a1 == 0.0;
  const int *bent = cache_.ent.data();
  double *kdx = k_.dx.data(), *kdy = k_.dy.data(), *kdz = k_.dz.data();
  double *kfb = k_.fbond_i.data(), *kst = k_.stretch.data(), *krk = k_.rk_i.data(), *kdr = k_.dr.data();
  const double vf = a.vfrac[0];
  // energy and virial of one half of a bond at local atom p, as peri/pmb tallies it:
  // ev_tally(p, p, nlocal, newton off, evdwl/2, 0, fbond*vfrac/2, del), summed here
  double e_acc = 0.0, v_acc[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
  auto tally_half = [&](int p, double earg, double fpair, double dx, double dy, double dz) {
    if (pair.eflag_global) {
      e_acc += 0.5 * earg;
      e_acc += 0.5 * earg;
    }
    if (pair.eflag_atom) {
      pair.eatom[p] += 0.5 * earg;
      pair.eatom[p] += 0.5 * earg;
    }
    if (pair.vflag_either) {
      const double v[6] = {dx * dx * fpair, dy * dy * fpair, dz * dz * fpair,
                           dx * dy * fpair, dx * dz * fpair, dy * dz * fpair};
      for (int c = 0; c < 6; c++) {
        if (pair.vflag_global) {
          v_acc[c] += 0.5 * v[c];
          v_acc[c] += 0.5 * v[c];
        }
        if (pair.vflag_atom) {
          pair.vatom[p][c] += 0.5 * v[c];
          pair.vatom[p][c] += 0.5 * v[c];
        }
      }
    }
  };

  for (int i = 0; i < nlocal; i++) {
    const int e0 = cache_.off[i], n = cache_.off[i + 1] - e0;
    if (n == 0) continue;
    if (prefetch_ && i + PREFETCH_AHEAD < nlocal) {
      const int ia = i + PREFETCH_AHEAD;
      prefetch_rows(rows, ia, cache_.off[ia + 1] - cache_.off[ia]);
    }
    const double xi = xb[3 * i], yi = xb[3 * i + 1], zi = xb[3 * i + 2];
    const int *erow = bent + e0;
    const tagint *prow = rows.tag_row(i);
    for (int k = 0; k < n; k++) {
      const int j = erow[k] & JMASK;
      kdx[k] = xi - xb[3 * j];
      kdy[k] = yi - xb[3 * j + 1];
      kdz[k] = zi - xb[3 * j + 2];
    }
    cache_bonds_uniform(n, kdx, kdy, kdz, rows.length_row(i), kv, delta, half_lc, kfb, kst, krk, kdr);

    // two partial sums per component, so that the adds into them do not wait on each other
    double fx[2] = {0.0, 0.0}, fy[2] = {0.0, 0.0}, fz[2] = {0.0, 0.0};
    double s0_next_i = s0_next[i];
    const double s0_now_i = s0[i];
    for (int k = 0; k < n; k++) {
      if (prow[k] == 0) continue;
      const int ent = erow[k], j = ent & JMASK;
      const double f1 = kfb[k];
      const double ddx = kdx[k] * f1, ddy = kdy[k] * f1, ddz = kdz[k] * f1;
      fx[k & 1] += ddx;
      fy[k & 1] += ddy;
      fz[k & 1] += ddz;
      const double stretch = kst[k];
      // with alpha = 0 every candidate is s00 itself: no max needed
      const double cand = alpha0 ? s001 : pmb::threshold_candidate(s001, a1, stretch);
      s0_next_i = s0_next_i > cand ? s0_next_i : cand;
      if (ent & BOTH) {
        fb[3 * j] -= ddx;
        fb[3 * j + 1] -= ddy;
        fb[3 * j + 2] -= ddz;
        if (alpha0) s0_next[j] = s001;
        else s0_next[j] = s0_next[j] > cand ? s0_next[j] : cand;
      }
      if (EV) {
        // one vfrac: both halves carry the same energy and virial
        const double evdwl = step.eflag ? pmb::bond_energy(krk[k], kdr[k]) : 0.0;
        tally_half(i, 0.5 * evdwl, 0.5 * f1 * vf, kdx[k], kdy[k], kdz[k]);
        if (ent & BOTH) tally_half(j, 0.5 * evdwl, 0.5 * f1 * vf, kdx[k], kdy[k], kdz[k]);
      }
      if (pmb::breaks_min_s0(stretch, s0_now_i, s0[j])) {
        rows.break_entry(i, k);
        if (ent & BOTH) rows.break_reverse(j, tag[i]);
      }
    }
    fb[3 * i] += fx[0] + fx[1];
    fb[3 * i + 1] += fy[0] + fy[1];
    fb[3 * i + 2] += fz[0] + fz[1];
    s0_next[i] = s0_next_i;
  }
  if (EV) {
    pair.eng_vdwl += e_acc;
    for (int c = 0; c < 6; c++) pair.virial[c] += v_acc[c];
  }
}

}    // namespace fastpair
}    // namespace pericrack
