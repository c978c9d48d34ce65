#include "fastpair/lps_path.h"

#include "fastpair/lps_kernel.h"

#include "lps/lps.h"
#include "pmb/pmb.h"

#include "pair.h"

#include <algorithm>
#include <cfloat>
#include <cmath>

namespace pericrack {
namespace fastpair {

void LpsPath::configure(const PeriBonds &bonds, const LpsCoeffs &coeffs, double lc, bool uniform)
{
  bonds_ = bonds;
  coeffs_ = coeffs;
  half_lc_ = 0.5 * lc;
  uniform_ = uniform;
}

void LpsPath::build(const AtomView &a, LAMMPS_NS::Domain *domain, bool periodic)
{
  const BondRows rows = bonds_.rows();
  double **x0 = a.x0;
  off_.resize(a.nlocal + 1);
  size_t e = 0;
  int widest = 0;
  for (int i = 0; i < a.nlocal; i++) {
    e += padded(rows.size(i));
    widest = std::max(widest, padded(rows.size(i)));
  }
  j_.resize(e);
  omega_.resize(e);
  r0_.resize(e);
  e = 0;
  for (int i = 0; i < a.nlocal; i++) {
    off_[i] = static_cast<int>(e);
    // the row's slots, then padding slots (i itself) up to a multiple of LPS_ROW_PAD
    for (int s = rows.size(i); s < padded(rows.size(i)); s++) {
      j_[e + s] = i;
      omega_[e + s] = 0.0;
      r0_[e + s] = 1.0;
    }
    for (int s = 0; s < rows.size(i); s++, e++) {
      const LAMMPS_NS::tagint t = rows.tag(i, s);
      const int j = t == 0 ? -1 : a.map(t);
      if (t != 0 && j < 0) rows.break_entry(i, s);    // a partner lost without breaking first
      // a broken slot names i itself, so that the kernels may evaluate every slot
      j_[e] = j < 0 ? i : j;
      omega_[e] = 0.0;
      r0_[e] = rows.length(i, s);
      if (j < 0) continue;
      double d0[3] = {x0[i][0] - x0[j][0], x0[i][1] - x0[j][1], x0[i][2] - x0[j][2]};
      if (periodic) minimum_image(domain, d0[0], d0[1], d0[2]);
      omega_[e] = lps::influence(std::sqrt(d0[0] * d0[0] + d0[1] * d0[1] + d0[2] * d0[2]));
    }
    e = off_[i] + padded(rows.size(i));
  }
  off_[a.nlocal] = static_cast<int>(e);
  smin_next_.resize(a.nlocal);
  for (std::vector<double> *v : {&k_.dx, &k_.dy, &k_.dz, &k_.out, &k_.stretch, &k_.e, &k_.lam, &k_.cand})
    v->resize(widest);
  k_.brk.resize(widest);
}

// atom i's row for the kernels, its bond vectors x_i - x_j filled in (with the minimum image in
// a periodic box)
LpsRow LpsPath::row(const AtomView &a, int i, const Step &step) const
{
  LpsRow b;
  b.n = off_[i + 1] - off_[i];
  b.j = j_.data() + off_[i];
  b.r0 = r0_.data() + off_[i];
  b.omega = omega_.data() + off_[i];
  b.vfrac = a.vfrac;
  b.type = a.type;
  b.delta_of_type = coeffs_.cut[a.type[i]];
  b.uniform = uniform_;
  b.vfrac1 = uniform_ ? a.vfrac[i] : 0.0;
  b.delta1 = uniform_ ? coeffs_.cut[1][1] : 0.0;
  b.half_lc = half_lc_;
  b.dx = k_.dx.data();
  b.dy = k_.dy.data();
  b.dz = k_.dz.data();
  const double *xf = a.x[0];    // LAMMPS' per-atom x is contiguous
  const double *xi = xf + 3 * static_cast<size_t>(i);
  if (!step.periodic) {
    lps_bond_vectors(b.n, b.j, xf, xi, k_.dx.data(), k_.dy.data(), k_.dz.data());
    return b;
  }
  for (int s = 0; s < b.n; s++) {
    const double *xj = xf + 3 * static_cast<size_t>(b.j[s]);
    double d[3] = {xi[0] - xj[0], xi[1] - xj[1], xi[2] - xj[2]};
    minimum_image(step.domain, d[0], d[1], d[2]);
    k_.dx[s] = d[0];
    k_.dy[s] = d[1];
    k_.dz[s] = d[2];
  }
  return b;
}

void LpsPath::dilatation(const AtomView &a, const double *m, double *theta, const Step &step) const
{
  const BondRows rows = bonds_.rows();
  for (int i = 0; i < a.nlocal; i++) {
    const LpsRow b = row(a, i, step);
    lps_dilatation_terms(b, k_.out.data());
    // summed in the row's order over the intact bonds, as peri/lps sums
    const LAMMPS_NS::tagint *tag = rows.tag_row(i);
    const double *term = k_.out.data();
    const int n = rows.size(i);
    double sum = 0.0;
    for (int s = 0; s < n; s++)
      if (tag[s] != 0) sum += term[s];
    theta[i] = lps::dilatation(sum, m[i]);
  }
}

void LpsPath::forces(const AtomView &a, const double *m, const double *theta, const Step &step, double *s0_next)
{
  const BondRows rows = bonds_.rows();
  LAMMPS_NS::Pair &pair = *step.pair;
  double **f = a.f;
  const double *vfrac = a.vfrac;
  const int *type = a.type;
  double *s0 = a.s0;
  const double *smin = a.smin;
  const int nlocal = a.nlocal;
  const bool ev = pair.evflag != 0;
  const double *fb = k_.out.data(), *st = k_.stretch.data(), *ext = k_.e.data(), *lam = k_.lam.data();
  const double *dx = k_.dx.data(), *dy = k_.dy.data(), *dz = k_.dz.data();
  for (int i = 0; i < nlocal; i++) {
    LpsRow b = row(a, i, step);
    const int it = type[i];
    b.theta = theta;
    b.m = m;
    b.theta_i = theta[i];
    b.m_i = m[i];
    b.bulk = coeffs_.bulk[it][it];
    b.shear = coeffs_.shear[it][it];
    b.smin_rule = host_smin_rule;
    b.state = host_smin_rule ? smin : s0;
    b.state_i = b.state[i];
    b.s00_of_type = coeffs_.s00[it];
    b.alpha_of_type = coeffs_.alpha[it];
    b.s00_1 = coeffs_.s00[1][1];
    b.alpha_1 = coeffs_.alpha[1][1];
    lps_force_terms(b, k_.out.data(), k_.stretch.data(), k_.e.data(), k_.lam.data(), k_.brk.data(), k_.cand.data());

    const LAMMPS_NS::tagint *tag = rows.tag_row(i);
    const double *r0 = b.r0;
    const unsigned char *brk = k_.brk.data();
    const double *cand = k_.cand.data();
    // the force on i summed onto what it holds (the contact forces), bond after bond
    double fi[3] = {f[i][0], f[i][1], f[i][2]};
    double smin_i = DBL_MAX, s0_i = s0_next[i];
    bool first = true;
    const int n = rows.size(i);
    for (int s = 0; s < n; s++) {
      if (tag[s] == 0) continue;
      const int j = b.j[s];
      fi[0] += dx[s] * fb[s];
      fi[1] += dy[s] * fb[s];
      fi[2] += dz[s] * fb[s];
      if (ev) {
        // peri/lps tallies half of the bond's share of W, as if i and j shared it
        const double ed = lps::deviatoric_extension(ext[s], b.theta_i, r0[s]);
        const double evdwl =
            step.eflag ? lps::deviatoric_energy_term(b.shear, b.m_i, b.omega[s], ed, vfrac[j], lam[s]) : 0.0;
        pair.ev_tally(i, i, nlocal, 0, 0.5 * evdwl, 0.0, 0.5 * fb[s] * vfrac[i], dx[s], dy[s], dz[s]);
      }
      if (brk[s]) rows.break_entry(i, s);
      smin_i = smin_i < st[s] ? smin_i : st[s];
      s0_i = first ? cand[s] : (s0_i > cand[s] ? s0_i : cand[s]);
      first = false;
    }
    f[i][0] = fi[0];
    f[i][1] = fi[1];
    f[i][2] = fi[2];
    s0_next[i] = s0_i;    // an atom without intact bonds keeps what it held (as peri/lps)
    smin_next_[i] = smin_i;
  }
  // the state the next step breaks by: s0 (the older hosts' rule; a diagnostic on newer ones)
  // and the smallest stretch, where none is the no-breaking sentinel -DBL_MAX
  for (int i = 0; i < nlocal; i++) s0[i] = s0_next[i];
  if (host_smin_rule)
    for (int i = 0; i < nlocal; i++) a.smin[i] = smin_next_[i] == DBL_MAX ? -DBL_MAX : smin_next_[i];
}

double LpsPath::memory_bytes() const
{
  return (double) (off_.capacity() + j_.capacity()) * sizeof(int) +
      (double) (omega_.capacity() + r0_.capacity() + smin_next_.capacity() + 8 * k_.dx.capacity()) * sizeof(double);
}

}    // namespace fastpair
}    // namespace pericrack
