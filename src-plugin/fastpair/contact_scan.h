// The short-range contact of pair_style peri/pmb/fast: the candidate pairs, taken from the
// neighbour list at each re-neighbouring (only the close pairs where the list is the full-horizon
// one), and each step the repulsion of those closer than their contact distance
// (pmb::contact_force_density). On the lattice grid most candidates are found from the grid's site
// arrays with contiguous loads (fastpair::grid_contact_sites); see docs/reference/pair_peri_pmb_fast.md.
#ifndef PERICRACK_FASTPAIR_CONTACT_SCAN_H
#define PERICRACK_FASTPAIR_CONTACT_SCAN_H

#include "fastpair/bond_path.h"

#include <vector>

namespace LAMMPS_NS {
class NeighList;
}

namespace pericrack {
namespace fastpair {

class GridPath;

// Per type pair (flat, itype * nt1 + jtype, nt1 = ntypes + 1): the pair style's contact
// stiffness (pmb::contact_stiffness, lps::contact_stiffness) and horizon.
struct ContactCoeffs {
  int nt1 = 0;
  std::vector<double> kshort, delta;
  // from the pair's setflag and cut and kshort_of(i, j, a, b) (a <= b: the type pair as set), for
  // the type pairs that are set (before init_one, which mirrors the coefficients)
  template <class K> void fill(int ntypes, int **setflag, double **cut, K kshort_of)
  {
    nt1 = ntypes + 1;
    kshort.assign(nt1 * nt1, 0.0);
    delta.assign(nt1 * nt1, 0.0);
    for (int i = 1; i <= ntypes; i++)
      for (int j = 1; j <= ntypes; j++) {
        const int a = i < j ? i : j, b = i < j ? j : i;    // pair_coeff sets the upper triangle
        if (!setflag[a][b]) continue;
        kshort[i * nt1 + j] = kshort_of(i, j, a, b);
        delta[i * nt1 + j] = cut[a][b];
      }
  }
};

class ContactScan {
 public:
  // The candidates from the list, in its orientation, with their reach from the reference
  // positions; copy: only the pairs within the contact range plus skin (the list is the
  // full-horizon one). grid: the lattice grid where it holds the bonds, else null.
  void rebuild(const AtomView &a, const LAMMPS_NS::NeighList *list, LAMMPS_NS::Domain *domain, double lc,
               double skin, bool copy, GridPath *grid);
  // One step: the contact forces (the coefficients of the pair), energy and virial into the pair.
  // grid: as given to rebuild, its site arrays holding this step's positions (GridPath::copy_in).
  void forces(const AtomView &a, const LAMMPS_NS::NeighList *list, const ContactCoeffs &coeffs, double lc,
              const Step &step, const GridPath *grid);
  LAMMPS_NS::bigint contacts() const { return ncontacts_; }    // contact forces applied so far
  size_t candidates() const { return cand_.j.size(); }
  double memory_bytes() const;

 private:
  void classify(const LAMMPS_NS::NeighList *list, int nall, GridPath &grid);
  int find_candidate(int i, int j) const;

  // per list entry ii its range begin[ii] .. begin[ii + 1] - 1 in j and reach_rsq: the other end j
  // as the list has it, and the squared distance it must come below to be in contact
  // (pmb::contact_reach_rsq)
  struct Candidates {
    std::vector<int> begin, j;
    std::vector<float> reach_rsq;
  } cand_;
  // On the lattice grid (classify): the site offsets whose candidates are found each step from
  // the site arrays and the largest reach among them; the other candidates (list entry and
  // candidate index); the list entry of each atom.
  struct SiteScan {
    bool on = false;
    std::vector<int> offsets;
    std::vector<double> offset_reach;
    std::vector<int> other_entry, other_k;
    std::vector<int> entry_of;
    std::vector<int> sites;    // scratch: sites found along one offset
  } scan_;
  std::vector<int> hits_;      // this step's candidates within their reach
  LAMMPS_NS::bigint ncontacts_ = 0;
};

}    // namespace fastpair
}    // namespace pericrack

#endif
