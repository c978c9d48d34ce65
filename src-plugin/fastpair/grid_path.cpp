#include "fastpair/grid_path.h"

#include "pmb/pmb.h"

#include "pair.h"

#include <algorithm>
#include <cfloat>
#include <climits>
#include <cmath>
#include <limits>

using LAMMPS_NS::tagint;

namespace pericrack {
namespace fastpair {

namespace {
constexpr int GRID_MARGIN = 8;    // sites beyond this rank's atoms along a split axis
}

void GridPath::configure(const PeriBonds &bonds, const PmbCoeffs &coeffs, double lc, const Settings &settings)
{
  bonds_ = bonds;
  coeffs_ = coeffs;
  lc_ = lc;
  // the caller releases the grid after this (a new layout, tables and site arrays for the new
  // settings; release() below), never updating it in place
  set_ = settings;
}

void GridPath::set_reference(const AtomView &a, MPI_Comm world)
{
  double m[6] = {DBL_MAX, DBL_MAX, DBL_MAX, DBL_MAX, DBL_MAX, DBL_MAX}, g[6];
  for (int i = 0; i < a.nlocal; i++)
    for (int c = 0; c < 3; c++) {
      m[c] = std::min(m[c], a.x0[i][c]);
      m[3 + c] = std::min(m[3 + c], -a.x0[i][c]);
    }
  MPI_Allreduce(m, g, 6, MPI_DOUBLE, MPI_MIN, world);
  for (int c = 0; c < 3; c++) {
    grid_.xref[c] = g[c];
    grid_.top[c] = g[c] <= -g[3 + c] ? static_cast<int>(std::nearbyint((-g[3 + c] - g[c]) / lc_)) : 0;
  }
}

void GridPath::release()
{
  ok_ = false;
  grid_.sites = 0;
  grid_.reach = -1;
  slots_.dirs.release();
  for (auto *v : {&grid_.site_of, &grid_.atom_of, &grid_.lattice}) std::vector<int>().swap(*v);
  std::vector<tagint>().swap(grid_.tag_on_site);
  std::vector<uint8_t>().swap(slots_.slot);
  for (auto *v : {&site_.x, &site_.y, &site_.z, &site_.s0, &site_.fx, &site_.fy, &site_.fz, &site_.smax})
    site_vector<double>().swap(*v);
  for (auto *v : {&site_.thr_hi, &site_.thr_lo, &site_.smin, &site_.ux, &site_.uy, &site_.uz, &site_.fxs, &site_.fys,
                  &site_.fzs})
    site_vector<float>().swap(*v);
}

double GridPath::memory_bytes() const
{
  double bytes = (double) (grid_.site_of.capacity() + grid_.atom_of.capacity() + grid_.lattice.capacity()) * sizeof(int) +
      (double) grid_.tag_on_site.capacity() * sizeof(tagint) + (double) slots_.dirs.bytes();
  bytes += (double) slots_.slot.capacity() + (double) slots_.breaks.capacity() * sizeof(long);
  for (auto *v : {&site_.x, &site_.y, &site_.z, &site_.s0, &site_.fx, &site_.fy, &site_.fz, &site_.smax})
    bytes += (double) v->capacity() * sizeof(double);
  for (auto *v : {&site_.thr_hi, &site_.thr_lo, &site_.smin, &site_.ux, &site_.uy, &site_.uz, &site_.fxs, &site_.fys,
                  &site_.fzs})
    bytes += (double) v->capacity() * sizeof(float);
  return bytes;
}

int GridPath::max_offset() const
{
  int omax = 0;
  for (int d = 0; d < slots_.dirs.size(); d++) omax = std::max(omax, slots_.dirs.offset(d));
  return omax;
}

void GridPath::park_empty_sites()
{
  const int gn = grid_.sites;
  for (int g = 0; g < gn; g++)
    if (grid_.atom_of[g] < 0) site_.x[g] = site_.y[g] = site_.z[g] = 1e300 * (1.0 + static_cast<double>(g) / gn);
}

// The bonds of local atom i into the slots (fill) or only their directions (!fill). Returns -1
// if one cannot be represented, else the number of directions that were new (with fill, no slot
// is written once one is new: the caller then starts again with the larger set).
int GridPath::scan_atom(const AtomView &a, int i, bool fill)
{
  const BondRows rows = bonds_.rows();
  const int *li = &grid_.lattice[3 * i];
  int added = 0;
  for (int s = 0; s < rows.size(i); s++) {
    if (!rows.intact(i, s)) continue;
    const int j = a.map(rows.tag(i, s));
    if (j < 0) {
      rows.break_entry(i, s);    // as peri/pmb: a partner this rank cannot see is dropped
      continue;
    }
    bool lower, fresh;
    const int d = slots_.dirs.find(li, &grid_.lattice[3 * j], lower, fresh);
    if (d < 0) return -1;
    added += fresh;
    if (!fill || added) continue;
    // the class of r0 in direction d and the block of the lower end: its exact bit pattern
    const int g = lower ? grid_.site_of[i] : grid_.site_of[j];
    const double r0 = rows.length(i, s);
    const int c = slots_.dirs.r0_class(d, g, r0, stiffness(a, r0), set_.max_classes);
    if (c < 0) return -1;
    uint8_t &slot = slots_.slot[static_cast<size_t>(d) * grid_.sites + g];
    if ((slot & (G_LO | G_HI)) && (slot & G_CLS) != c) return -1;
    const uint8_t bit = lower ? G_LO : G_HI;
    if (!(slot & bit)) slots_.halves++;
    slot |= static_cast<uint8_t>(bit | c);
  }
  return added;
}

// Lattice coordinates and sites of all local and ghost atoms (grid shape as set); false if an atom
// is off the lattice or the grid, or two share a site.
bool GridPath::place_atoms(const AtomView &a)
{
  const int nall = a.nall();
  Grid &G = grid_;
  G.lattice.resize(3 * static_cast<size_t>(nall));
  G.site_of.resize(nall);
  G.atom_of.assign(G.sites, -1);
  G.tag_on_site.resize(G.sites);
  for (int p = 0; p < nall; p++) {
    int *l = &G.lattice[3 * p];
    if (!lattice_coords(a.x0[p], G.xref, lc_, l)) return false;
    long g = 0;
    for (int c = 0; c < 3; c++) {
      const int k = l[c] - G.lo[c];
      if (k < 0 || k >= G.ext[c]) return false;
      g += k * G.stride[c];
    }
    if (G.atom_of[g] >= 0) return false;
    G.atom_of[g] = p;
    G.site_of[p] = static_cast<int>(g);
    G.tag_on_site[g] = a.tag[p];
  }
  return true;
}

// The stiffness factor of a bond of reference length r0: c V_j lambda(r0), V_j being one volume
// for all atoms on this path.
double GridPath::stiffness(const AtomView &a, double r0) const
{
  return coeffs_.kspring[1][1] * a.vfrac[0] * pmb::horizon_scale(r0, coeffs_.cut[1][1], 0.5 * lc_);
}

// Builds the grid from the partner rows; false (grid released) when the atoms are not on the
// sites of one simple cubic lattice, the box grid would be much larger than the atom count, a
// direction has more than max_classes distinct r0 in a block, or the two halves of a bond disagree
// on r0.
// Along an axis where this rank does not hold the whole system the grid reaches GRID_MARGIN sites
// further, so that it survives atoms migrating between ranks (update).
bool GridPath::build(const AtomView &a)
{
  ok_ = false;
  const int nlocal = a.nlocal, nall = a.nall();
  if (nlocal == 0 || !bonds_.built()) return release(), false;
  int lo[3] = {INT_MAX, INT_MAX, INT_MAX}, hi[3] = {INT_MIN, INT_MIN, INT_MIN};
  for (int p = 0; p < nall; p++) {
    int l[3];
    if (!lattice_coords(a.x0[p], grid_.xref, lc_, l)) return release(), false;
    for (int c = 0; c < 3; c++) {
      lo[c] = std::min(lo[c], l[c]);
      hi[c] = std::max(hi[c], l[c]);
    }
  }
  const GridShape shape = grid_shape(lo, hi, grid_.top, GRID_MARGIN);
  if (shape.sites > 4.0 * nall + 4096.0 || shape.sites > 1e9) return release(), false;
  const int gn = static_cast<int>(shape.sites);
  const double delta = coeffs_.cut[1][1];
  const int R = static_cast<int>(delta / lc_) + 1;
  GridDirections &dirs = slots_.dirs;
  // directions are oriented by their site offset: a new shape of the grid starts them afresh
  if (gn != grid_.sites || R != grid_.reach || !std::equal(shape.stride, shape.stride + 3, grid_.stride)) {
    dirs.reset(R, shape.stride, lc_, gn, set_.block);
    grid_.sites = gn;
    grid_.reach = R;
    std::copy(shape.stride, shape.stride + 3, grid_.stride);
  }
  std::copy(shape.lo, shape.lo + 3, grid_.lo);
  std::copy(shape.ext, shape.ext + 3, grid_.ext);
  std::copy(shape.order, shape.order + 3, grid_.order);
  if (!place_atoms(a)) return release(), false;

  if (dirs.size() == 0) {
    for (int i = 0; i < nlocal; i++)
      if (scan_atom(a, i, false) < 0) return release(), false;
  }
  if (dirs.size() == 0) return release(), false;    // no bonds
  for (int tries = 0;; tries++) {
    slots_.slot.assign(static_cast<size_t>(dirs.size()) * gn + G_PAD, 0);
    dirs.clear_classes();
    slots_.halves = 0;
    int added = 0;
    // in site order, so that the slots written move along each direction's row
    for (int g = 0; g < gn && added == 0; g++) {
      const int i = grid_.atom_of[g];
      if (i >= 0 && i < nlocal) added = scan_atom(a, i, true);
    }
    if (added < 0 || tries > 1) return release(), false;
    if (added == 0) break;
  }
  for (auto *v : {&site_.x, &site_.y, &site_.z, &site_.s0, &site_.fx, &site_.fy, &site_.fz}) v->assign(gn + G_PAD, 0.0);
  site_.smax.assign(gn + G_PAD, -std::numeric_limits<double>::infinity());
  for (auto *v : {&site_.thr_hi, &site_.thr_lo}) v->assign(gn + G_PAD, 0.0f);
  if (set_.single)
    for (auto *v : {&site_.ux, &site_.uy, &site_.uz, &site_.fxs, &site_.fys, &site_.fzs}) v->assign(gn + G_PAD, 0.0f);
  site_.smin.assign(gn + G_PAD, std::numeric_limits<float>::infinity());
  ok_ = true;
  grid_.nlocal = nlocal;
  return true;
}

// On a re-neighbouring, updates the grid in place: atoms keep their sites (a site is a reference
// position), so only the ends that stopped or started being local here, and partners that this
// rank no longer sees, change slots; the bonds of an atom that became local here may bring r0
// classes, made with their stiffness. False (the caller builds afresh) if an atom falls outside
// the grid, a bond needs a new direction or more classes than a table holds, or a partner entry
// was zeroed by other code since the last build or update (bonds only break: the count of intact
// halves would differ).
bool GridPath::update(const AtomView &a)
{
  const int nlocal = a.nlocal;
  if (!ok_ || !bonds_.built() || nlocal == 0) return false;
  std::vector<int> prev;
  prev.swap(grid_.atom_of);
  const std::vector<tagint> prev_tag(grid_.tag_on_site);
  if (!place_atoms(a)) return false;
  const int old_nlocal = grid_.nlocal, ndir = slots_.dirs.size(), gn = grid_.sites;
  const std::vector<int> &atom_of = grid_.atom_of;
  std::vector<uint8_t> &slot = slots_.slot;
  const BondRows rows = bonds_.rows();
  auto was_local = [&](int g) { return prev[g] >= 0 && prev[g] < old_nlocal; };
  auto is_local = [&](int g) { return atom_of[g] >= 0 && atom_of[g] < nlocal; };
  auto clear = [&](size_t k, uint8_t bit) {
    if (slot[k] & bit) slots_.halves--;
    slot[k] &= static_cast<uint8_t>(~bit);
  };
  for (int g = 0; g < gn; g++) {
    const bool left = was_local(g) && !is_local(g), gone = prev[g] >= 0 && atom_of[g] < 0;
    if (!left && !gone) continue;
    for (int d = 0; d < ndir; d++) {
      const int off = slots_.dirs.offset(d);
      const size_t up = static_cast<size_t>(d) * gn + g, down = up - off;    // g lower / upper end
      if (left) {
        clear(up, G_LO);
        if (g >= off) clear(down, G_HI);
      }
      if (!gone) continue;
      // a partner this rank no longer sees: dropped at its local ends, as peri/pmb does
      if (g + off < gn && (slot[up] & G_HI)) {
        if (is_local(g + off)) rows.break_reverse(atom_of[g + off], prev_tag[g]);
        clear(up, G_HI);
      }
      if (g >= off && (slot[down] & G_LO)) {
        if (is_local(g - off)) rows.break_reverse(atom_of[g - off], prev_tag[g]);
        clear(down, G_LO);
      }
    }
  }
  for (int g = 0; g < gn; g++)
    if (is_local(g) && !was_local(g) && scan_atom(a, atom_of[g], true) != 0) return false;
  long intact = 0;
  for (int i = 0; i < nlocal; i++) intact += bonds_.intact_count(i);
  if (intact != slots_.halves) return false;
  grid_.nlocal = nlocal;
  return true;
}

// This step's positions and thresholds into the site arrays (in site order: the site arrays are
// written in sequence and the atoms' rows read; the atoms' order is LAMMPS', by spatial bins, not
// the grid's), and whether every threshold is the same (the breaking rule of alpha = 0), so that
// the kernels need not load them. The positions in double always (the contact scan reads
// them); for the single kernel also each site's displacement from its lattice position, in
// double, rounded to single: the sites' lattice coordinates are counted along the site order (a
// site's index is the mixed-radix number of its coordinates, grid_.order its digits from the fastest), so
// that only the atoms' positions are read.
void GridPath::copy_in(const AtomView &a, const ThresholdState &thr, GridKernel kernel)
{
  double **x = a.x;
  const double *s0 = thr.s0_now;
  const int *aog = grid_.atom_of.data();
  double *gx = site_.x.data(), *gy = site_.y.data(), *gz = site_.z.data(), *gs0 = site_.s0.data();
  float *th = site_.thr_hi.data(), *tl = site_.thr_lo.data();
  float *u[3] = {site_.ux.data(), site_.uy.data(), site_.uz.data()};
  const bool f32 = kernel != GridKernel::Double, single = kernel == GridKernel::Single;
  bool uniform = true;
  const double s0_first = a.nall() > 0 ? s0[0] : 0.0;
  int l[3], lend[3];
  for (int c = 0; c < 3; c++) {
    l[c] = grid_.lo[c];
    lend[c] = grid_.lo[c] + grid_.ext[c];
  }
  for (int g = 0; g < grid_.sites; g++) {
    const int p = aog[g];
    if (p >= 0) {
      gx[g] = x[p][0];
      gy[g] = x[p][1];
      gz[g] = x[p][2];
      if (single)
        for (int c = 0; c < 3; c++) u[c][g] = static_cast<float>(x[p][c] - (grid_.xref[c] + l[c] * lc_));
      if (!f32) gs0[g] = s0[p];
      uniform &= s0[p] == s0_first;
    }
    if (single)    // the next site's coordinates (an axis of extent 1 carries at once)
      for (const int c : grid_.order) {
        if (++l[c] < lend[c]) break;
        l[c] = grid_.lo[c];
      }
  }
  // the float kernels read the per-site float pairs only where the thresholds differ
  if (f32 && !uniform)
    for (int g = 0; g < grid_.sites; g++)
      if (aog[g] >= 0) split_threshold(s0[aog[g]], th[g], tl[g]);
  site_.one_threshold = uniform;
  site_.threshold = s0_first;
}

void GridPath::forces(const AtomView &a, ThresholdState &thr, const Step &step)
{
  LAMMPS_NS::Pair &pair = *step.pair;
  const int nlocal = a.nlocal, gn = grid_.sites;
  double **f = a.f;
  const int *aog = grid_.atom_of.data();
  // per-atom tallies or tally computes: the force pass without, then a scalar tally pass
  const bool scalar_ev = pair.evflag && (pair.eflag_atom || pair.vflag_atom || step.tally_computes);
  const GridKernel kernel = step.kernel;
  const bool f32 = kernel != GridKernel::Double;
  const bool uniform = site_.one_threshold;
  // the force and statistic arrays hold 0 and -inf (+inf) at every site here: set so by the grid
  // build, written by the kernels at local sites only, and reset there by the copy-out below

  GridArgs g;
  g.gn = gn;
  g.ndir = slots_.dirs.size();
  g.goff = slots_.dirs.offsets();
  g.slot = slots_.slot.data();
  g.tab = slots_.dirs.tables();
  g.ncls = slots_.dirs.classes();
  g.tab_block = slots_.dirs.block();
  g.tab_blocks = slots_.dirs.blocks();
  g.x = site_.x.data();
  g.y = site_.y.data();
  g.z = site_.z.data();
  g.s0 = site_.s0.data();
  g.s0_uniform = uniform;
  g.s0_value = site_.threshold;
  g.fx = site_.fx.data();
  g.fy = site_.fy.data();
  g.fz = site_.fz.data();
  g.smax = site_.smax.data();
  g.smin = site_.smin.data();
  g.xi_d = slots_.dirs.xi();
  g.thr_hi = site_.thr_hi.data();
  g.thr_lo = site_.thr_lo.data();
  g.ux = site_.ux.data();
  g.uy = site_.uy.data();
  g.uz = site_.uz.data();
  g.fxs = site_.fxs.data();
  g.fys = site_.fys.data();
  g.fzs = site_.fzs.data();
  g.s00 = thr.s00;
  g.alpha = thr.alpha;
  g.vf = a.vfrac[0];
  g.eng = pair.evflag && !scalar_ev && pair.eflag_global && step.eflag;
  g.vir = pair.evflag && !scalar_ev && pair.vflag_global;
  g.block = set_.block;
  g.gather = set_.gather;
  slots_.breaks.clear();
  const double tk = MPI_Wtime();
  if (kernel == GridKernel::Single) grid_forces_single(g, slots_.breaks);
  else if (kernel == GridKernel::Mixed) grid_forces_mixed(g, slots_.breaks);
  else grid_forces_double(g, slots_.breaks);
  stats_.kernel_s += MPI_Wtime() - tk;
  (kernel == GridKernel::Single ? stats_.single_steps : f32 ? stats_.mixed_steps : stats_.double_steps)++;
  if (!f32 && uniform) stats_.one_threshold_steps++;
  if (scalar_ev) tally_scalar(a, step);
  pair.eng_vdwl += g.esum;
  for (int c = 0; c < 6; c++) pair.virial[c] += g.vsum[c];

  // the threshold statistic: the largest s00 - alpha * stretch over the intact bonds, which for
  // alpha >= 0 (init_style) is s00 - alpha * (the smallest stretch)
  const double inf = std::numeric_limits<double>::infinity();
  double *s0_next = thr.s0_next;
  for (int s = 0; s < gn; s++) {
    const int i = aog[s];
    if (i < 0 || i >= nlocal) continue;
    if (kernel == GridKernel::Single) {
      f[i][0] += static_cast<double>(site_.fxs[s]);
      f[i][1] += static_cast<double>(site_.fys[s]);
      f[i][2] += static_cast<double>(site_.fzs[s]);
      site_.fxs[s] = site_.fys[s] = site_.fzs[s] = 0.0f;
    } else {
      f[i][0] += site_.fx[s];
      f[i][1] += site_.fy[s];
      f[i][2] += site_.fz[s];
      site_.fx[s] = site_.fy[s] = site_.fz[s] = 0.0;
    }
    if (!f32) {
      s0_next[i] = site_.smax[s];
      site_.smax[s] = -inf;
    } else {
      const float smin = site_.smin[s];
      if (std::isinf(smin) && smin > 0) s0_next[i] = -inf;
      else s0_next[i] = thr.alpha == 0.0 ? thr.s00 : pmb::threshold_candidate(thr.s00, thr.alpha, static_cast<double>(smin));
      site_.smin[s] = std::numeric_limits<float>::infinity();
    }
  }

  // bonds that broke: both local halves in the partner rows (damage/atom, precut and crack/tip
  // read them), and the slot
  const tagint *tag = a.tag;
  const BondRows rows = bonds_.rows();
  for (long b : slots_.breaks) {
    const int d = static_cast<int>(b / gn), s = static_cast<int>(b % gn);
    uint8_t &slot = slots_.slot[b];
    const int ilo = aog[s], ihi = aog[s + slots_.dirs.offset(d)];
    if (slot & G_LO) rows.break_reverse(ilo, tag[ihi]), slots_.halves--;
    if (slot & G_HI) rows.break_reverse(ihi, tag[ilo]), slots_.halves--;
    slot = 0;
  }
}

// energy and virial through ev_tally for each local half (per-atom tallies, tally computes): the
// bond arithmetic of the kernel, scalar (pmb/pmb.h)
void GridPath::tally_scalar(const AtomView &a, const Step &step)
{
  LAMMPS_NS::Pair &pair = *step.pair;
  const int nlocal = a.nlocal, gn = grid_.sites;
  const double vf = a.vfrac[0];
  const double *gx = site_.x.data(), *gy = site_.y.data(), *gz = site_.z.data();
  for (int d = 0; d < slots_.dirs.size(); d++) {
    const int off = slots_.dirs.offset(d);
    const uint8_t *sl = &slots_.slot[static_cast<size_t>(d) * gn];
    for (int g = 0; g + off < gn; g++) {
      if (!(sl[g] & (G_LO | G_HI))) continue;
      const double *t = slots_.dirs.table(d, g);
      const double dx = gx[g] - gx[g + off], dy = gy[g] - gy[g + off], dz = gz[g] - gz[g + off];
      const pmb::Bond b = pmb::bond(dx * dx + dy * dy + dz * dz, t[sl[g] & G_CLS], t[G_NCLS + (sl[g] & G_CLS)]);
      const double ehalf = step.eflag ? pmb::half_bond_energy(b.rk, b.dr) : 0.0;
      if (sl[g] & G_LO) {
        const int i = grid_.atom_of[g];
        pair.ev_tally(i, i, nlocal, 0, ehalf, 0.0, 0.5 * b.fbond * vf, dx, dy, dz);
      }
      if (sl[g] & G_HI) {
        const int i = grid_.atom_of[g + off];
        pair.ev_tally(i, i, nlocal, 0, ehalf, 0.0, 0.5 * b.fbond * vf, -dx, -dy, -dz);
      }
    }
  }
}

}    // namespace fastpair
}    // namespace pericrack
