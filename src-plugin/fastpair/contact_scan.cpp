#include "fastpair/contact_scan.h"

#include "fastpair/grid_kernel.h"
#include "fastpair/grid_path.h"
#include "pmb/pmb.h"

#include "domain.h"
#include "neigh_list.h"
#include "pair.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>


namespace pericrack {
namespace fastpair {

void ContactScan::rebuild(const AtomView &a, const LAMMPS_NS::NeighList *list, LAMMPS_NS::Domain *domain,
                          double lc, double skin, bool copy, GridPath *grid)
{
  double **x = a.x, **x0 = a.x0;
  const bool periodic = domain->xperiodic || domain->yperiodic || domain->zperiodic;
  const double reach = pmb::CONTACT_LC * lc + skin;
  const double reach2 = reach * reach;
  cand_.begin.assign(list->inum + 1, 0);
  cand_.j.clear();
  cand_.reach_rsq.clear();
  for (int ii = 0; ii < list->inum; ii++) {
    const int i = list->ilist[ii];
    const int *jl = list->firstneigh[i];
    for (int k = 0; k < list->numneigh[i]; k++) {
      const int j = jl[k] & NEIGHMASK;
      if (copy) {
        const double dx = x[i][0] - x[j][0], dy = x[i][1] - x[j][1], dz = x[i][2] - x[j][2];
        if (!(dx * dx + dy * dy + dz * dz < reach2)) continue;
      }
      double dx0 = x0[i][0] - x0[j][0], dy0 = x0[i][1] - x0[j][1], dz0 = x0[i][2] - x0[j][2];
      if (periodic) pericrack::minimum_image(domain, dx0, dy0, dz0);
      cand_.j.push_back(jl[k]);
      cand_.reach_rsq.push_back(pmb::contact_reach_rsq(dx0 * dx0 + dy0 * dy0 + dz0 * dz0, lc));
    }
    cand_.begin[ii + 1] = static_cast<int>(cand_.j.size());
  }
  scan_.offsets.clear();
  scan_.offset_reach.clear();
  scan_.other_entry.clear();
  scan_.other_k.clear();
  scan_.on = grid && grid->ok() && grid_kernels_available();
  if (scan_.on) classify(list, a.nall(), *grid);
}

// On the lattice grid, the candidates whose two sites are a site offset apart that many
// candidates share (the axis and face-diagonal neighbours) are found each step from the site
// arrays, with contiguous loads over every site pair that far apart (grid_contact_sites); the
// others (few: pairs that came close across a crack, or at an offset with few candidates) are
// tested one by one.
void ContactScan::classify(const LAMMPS_NS::NeighList *list, int nall, GridPath &grid)
{
  const std::vector<int> &begin = cand_.begin, &cj = cand_.j;
  scan_.entry_of.assign(nall, -1);
  for (int ii = 0; ii < list->inum; ii++) scan_.entry_of[list->ilist[ii]] = ii;
  grid.park_empty_sites();
  // candidates per site offset (up to the bonds' largest) and the largest reach among them
  const int omax = grid.max_offset();
  std::vector<int> count(omax + 1, 0);
  std::vector<float> most(omax + 1, 0.0f);
  const int *gof = grid.site_of();
  auto offset_of = [&](int i, int k) { return std::abs(gof[cj[k] & NEIGHMASK] - gof[i]); };
  for (int ii = 0; ii < list->inum; ii++) {
    const int i = list->ilist[ii];
    for (int k = begin[ii]; k < begin[ii + 1]; k++) {
      const int o = offset_of(i, k);
      if (o == 0 || o > omax) continue;
      count[o]++;
      most[o] = std::max(most[o], cand_.reach_rsq[k]);
    }
  }
  // an offset is scanned when its candidates number a sixteenth of the sites or more
  std::vector<char> scanned(omax + 1, 0);
  for (int o = 1; o <= omax; o++)
    if (16L * count[o] >= grid.sites()) {
      scanned[o] = 1;
      scan_.offsets.push_back(o);
      scan_.offset_reach.push_back(static_cast<double>(most[o]));
    }
  for (int ii = 0; ii < list->inum; ii++) {
    const int i = list->ilist[ii];
    for (int k = begin[ii]; k < begin[ii + 1]; k++) {
      const int o = offset_of(i, k);
      if (o == 0 || o > omax || !scanned[o]) scan_.other_entry.push_back(ii), scan_.other_k.push_back(k);
    }
  }
}

// the candidate entry of the pair (i, j) in i's candidates, -1 if i has none for j
int ContactScan::find_candidate(int i, int j) const
{
  const int ii = scan_.entry_of[i];
  if (ii < 0) return -1;
  for (int k = cand_.begin[ii]; k < cand_.begin[ii + 1]; k++)
    if ((cand_.j[k] & NEIGHMASK) == j) return k;
  return -1;
}

void ContactScan::forces(const AtomView &a, const LAMMPS_NS::NeighList *list, const ContactCoeffs &coeffs, double lc,
                         const Step &step, const GridPath *grid)
{
  LAMMPS_NS::Pair &pair = *step.pair;
  double **f = a.f;
  double **x = a.x;
  double **x0 = a.x0;
  const double *vfrac = a.vfrac;
  const int *type = a.type;
  const int nlocal = a.nlocal;
  const int newton_pair = step.newton_pair;
  const std::vector<int> &begin = cand_.begin, &cj = cand_.j;
  double evdwl = 0.0;
  // LAMMPS' per-atom x is contiguous: one load less per pair (no list entries: x may be null)
  const double *xf = list->inum > 0 ? x[0] : nullptr;
  // candidate k of list entry ii within its reach (most pairs, not in contact, leave here
  // without a square root)
  auto in_reach = [&](int ii, int k) {
    const double *xi = xf + 3 * static_cast<size_t>(list->ilist[ii]);
    const double *xj = xf + 3 * static_cast<size_t>(cj[k] & NEIGHMASK);
    const double delx = xi[0] - xj[0], dely = xi[1] - xj[1], delz = xi[2] - xj[2];
    return !(delx * delx + dely * dely + delz * delz >= cand_.reach_rsq[k]);
  };

  // the candidates within their reach, in candidate order
  hits_.clear();
  if (scan_.on) {
    const int *atom_of = grid->atom_of();
    for (size_t q = 0; q < scan_.offsets.size(); q++) {
      const int off = scan_.offsets[q];
      scan_.sites.clear();
      grid_contact_sites(grid->x(), grid->y(), grid->z(), grid->sites(), off, scan_.offset_reach[q], scan_.sites);
      for (const int g : scan_.sites) {
        const int lo = atom_of[g], hi = atom_of[g + off];
        if (lo < 0 || hi < 0) continue;
        // the pair's candidate entry, in the list of whichever end holds it
        int owner = lo, k = find_candidate(lo, hi);
        if (k < 0) k = find_candidate(owner = hi, lo);
        if (k >= 0 && in_reach(scan_.entry_of[owner], k)) hits_.push_back(k);
      }
    }
    for (size_t q = 0; q < scan_.other_k.size(); q++)
      if (in_reach(scan_.other_entry[q], scan_.other_k[q])) hits_.push_back(scan_.other_k[q]);
    std::sort(hits_.begin(), hits_.end());
  } else {
    for (int ii = 0; ii < list->inum; ii++)
      for (int k = begin[ii]; k < begin[ii + 1]; k++)
        if (in_reach(ii, k)) hits_.push_back(k);
  }

  int ii = 0;
  for (const int k : hits_) {
    while (begin[ii + 1] <= k) ii++;
    const int i = list->ilist[ii], j = cj[k] & NEIGHMASK;
    const double delx = x[i][0] - x[j][0], dely = x[i][1] - x[j][1], delz = x[i][2] - x[j][2];
    const double rsq = delx * delx + dely * dely + delz * delz;
    double delx0 = x0[i][0] - x0[j][0], dely0 = x0[i][1] - x0[j][1], delz0 = x0[i][2] - x0[j][2];
    if (step.periodic) pericrack::minimum_image(step.domain, delx0, dely0, delz0);
    const double rsq0 = delx0 * delx0 + dely0 * dely0 + delz0 * delz0;
    const int itype = type[i], jtype = type[j];
    const double r = sqrt(rsq);
    const double d_ij = pmb::contact_distance(rsq0, lc);
    if (!(r < d_ij)) continue;
    ncontacts_++;
    const double dr = r - d_ij;
    const int tp = itype * coeffs.nt1 + jtype;
    const double rk = pmb::contact_force_density(coeffs.kshort[tp], vfrac[j], dr, coeffs.delta[tp]);
    const double fpair = pmb::force_factor(rk, r);
    f[i][0] += delx * fpair;
    f[i][1] += dely * fpair;
    f[i][2] += delz * fpair;
    if (newton_pair || j < nlocal) {
      f[j][0] -= delx * fpair;
      f[j][1] -= dely * fpair;
      f[j][2] -= delz * fpair;
    }
    if (step.eflag) evdwl = pmb::bond_energy(rk, dr);
    if (pair.evflag) pair.ev_tally(i, j, nlocal, newton_pair, evdwl, 0.0, fpair * vfrac[i], delx, dely, delz);
  }
}

double ContactScan::memory_bytes() const
{
  return (double) (cand_.begin.capacity() + cand_.j.capacity()) * sizeof(int) +
      (double) cand_.reach_rsq.capacity() * sizeof(float);
}

}    // namespace fastpair
}    // namespace pericrack
