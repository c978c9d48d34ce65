// The one place that touches the internals of LAMMPS' PERI package and the parts of the LAMMPS API
// that differ between the supported hosts (29Sep2021, 4Feb2025, 4Jul2026).
//
// FixPeriNeigh keeps the bond families in protected members and grants access only to a fixed
// list of friend classes. PeriBonds reaches them through pointers-to-member taken in a derived
// class (legal C++, no copy of PERI code, no layout assumptions beyond the header).
//
// The host is told by PERICRACK_LAMMPS_DATE (YYYYMMDD of the host's version.h, set by
// CMakeLists.txt at configure time). Every host-version #if of the plugin is in this header and
// in peri_bonds.cpp; the rest of the plugin asks the functions and constants below.
#ifndef PERICRACK_PERI_BONDS_H
#define PERICRACK_PERI_BONDS_H

#include "domain.h"
#include "lmptype.h"

#include <string>

#ifndef PERICRACK_LAMMPS_DATE
#error "PERICRACK_LAMMPS_DATE (the host LAMMPS version as YYYYMMDD) must be set by the build"
#endif

// API generation: the refactored LAMMPS of 2022 on (get_fix_by_style, get_region_by_id,
// add_request, the PairPeri base class), first seen here in 4Feb2025
#define PERICRACK_HOST_NEW_API (PERICRACK_LAMMPS_DATE >= 20220324)
// minimum_image(FLERR, dx, dy, dz): after 4Feb2025 (first seen here in 4Jul2026)
#define PERICRACK_HOST_MINIMG_FLERR (PERICRACK_LAMMPS_DATE > 20250204)
// Neighbor::init takes the smallest cutoff over the pair's and the requests' custom ones (and
// keeps only a custom cutoff above it): after 4Feb2025 (first seen here in 4Jul2026). In 4Feb2025
// it is the pair's alone, so a custom cutoff below the pair's is always dropped.
#define PERICRACK_HOST_REQ_CUTNEIGHMIN (PERICRACK_LAMMPS_DATE > 20250204)
// stock PMB breaks a bond when stretch > s00 - alpha * max(smin_i, smin_j), with a per-atom
// atom->smin: after 4Feb2025 (first seen here in 4Jul2026); before, when stretch > min(s0_i, s0_j)
#define PERICRACK_HOST_SMIN_RULE (PERICRACK_LAMMPS_DATE > 20250204)

namespace LAMMPS_NS {
class Atom;
class LAMMPS;
class Fix;
class FixPeriNeigh;
class Pair;
class Region;
}    // namespace LAMMPS_NS

namespace pericrack {

// The host's version date (YYYYMMDD).
constexpr int host_date = PERICRACK_LAMMPS_DATE;
// True when the host's peri/pmb breaks bonds by the per-atom minimum stretch rule (see above).
constexpr bool host_smin_rule = PERICRACK_HOST_SMIN_RULE;

// One pass over the bond families (a setup, one step of a pair style): valid while LAMMPS does not
// grow, sort or exchange the atoms. Each local atom i has a row of partner entries s = 0..size(i)-1,
// intact (the partner's global ID) or broken; each entry has its reference length. A style reads
// through this view and breaks only through it. The rows are contiguous per atom, so a kernel may
// read a whole row (tag_row, length_row).
class BondRows {
 public:
  BondRows() = default;
  int size(int i) const { return npartner_[i]; }
  bool intact(int i, int s) const { return partner_[i][s] != 0; }
  LAMMPS_NS::tagint tag(int i, int s) const { return partner_[i][s]; }     // 0: broken
  double length(int i, int s) const { return r0_[i][s]; }                  // reference length
  const LAMMPS_NS::tagint *tag_row(int i) const { return partner_[i]; }
  const double *length_row(int i) const { return r0_[i]; }
  // one half of a bond: local atom i's entry s
  void break_entry(int i, int s) const { partner_[i][s] = 0; }
  // the other half: local atom j's entries of the partner ID itag
  void break_reverse(int j, LAMMPS_NS::tagint itag) const
  {
    LAMMPS_NS::tagint *p = partner_[j];
    const int n = npartner_[j];
    for (int s = 0; s < n; s++)
      if (p[s] == itag) p[s] = 0;
  }
  // Number of atom i's intact entries (a count over the row without exits, which the compiler
  // vectorises; size(i) when none is broken).
  int intact_count(int i) const
  {
    const LAMMPS_NS::tagint *p = partner_[i];
    const int np = npartner_[i];
    int n = 0;
    for (int s = 0; s < np; s++) n += p[s] != 0;
    return n;
  }
  // rewrites entry s of row i: for a reordering of the row's own entries (the fast pair's cache
  // keeps its ghost bonds at the rows' ends)
  void set_entry(int i, int s, LAMMPS_NS::tagint tag, double r0) const
  {
    partner_[i][s] = tag;
    r0_[i][s] = r0;
  }
  // the same rows in the same storage (LAMMPS has not reallocated them since `o` was taken)
  bool same_storage(const BondRows &o) const { return npartner_ == o.npartner_ && partner_ == o.partner_; }
  // the row pointers, for the pair's prefetch of later rows (no access through them)
  const void *row_address(int i) const { return partner_[i]; }
  const void *length_address(int i) const { return r0_[i]; }

 private:
  friend class PeriBonds;
  int *npartner_ = nullptr;
  LAMMPS_NS::tagint **partner_ = nullptr;
  double **r0_ = nullptr;
};

class PeriBonds {
 public:
  // Finds the PERI_NEIGH fix that the peri pair styles add during init(); nullptr when absent.
  static PeriBonds find(LAMMPS_NS::LAMMPS *lmp);

  PeriBonds() : lmp_(nullptr), fix_(nullptr) {}
  bool valid() const { return fix_ != nullptr; }
  bool built() const;                     // bond families exist (first run set up, or restart)
  void build(int vflag);                  // build them now, as FixPeriNeigh::setup() would
  BondRows rows() const;                  // this pass's view of the rows
  int max_row() const;                    // the longest row (the rows' allocated width)

  // For each intact bond of local atom i: f(s, j, r0) with j the partner's local or ghost index
  // (atom->map; -1 when this rank does not see it) and r0 its reference length.
  template <class F> void each_intact(int i, F &&f) const
  {
    const BondRows r = rows();
    const int n = r.size(i);
    for (int s = 0; s < n; s++)
      if (r.intact(i, s)) f(s, map(r.tag(i, s)), r.length(i, s));
  }
  // Breaks the bond of local atom i's entry s: both halves where the partner is a local atom.
  void break_bond(int i, int s) const;
  int intact_count(int i) const { return rows().intact_count(i); }
  // Sum of the volumes of atom i's intact partners (the numerator of damage/atom).
  double intact_volume(int i) const;
  // PERI's partner volume of atom i, the denominator of damage/atom (FixPeriNeigh::vinter).
  double partner_volume(int i) const;
  void set_partner_volume(int i, double v) const;
  // The weighted volume m_i of the state-based styles (FixPeriNeigh::wvolume; the host sums it at
  // the families' build over every bond and keeps it, however many bonds break later).
  double weighted_volume(int i) const;
  // Sums m_i again over the intact bonds of every local atom, as the host does at the build
  // (lps::weighted_volume_term over the reference positions, the pair's cutoff as the horizon) but
  // with the minimum image in periodic dimensions, and sends the new values to the ghosts.
  // Collective.
  void recompute_weighted_volume() const;
  // PERI's bond fix sums m_i at the build for the pair styles it knows by name (peri/lps, ...):
  // for a pair derived from peri/lps under another name, make it sum m_i as for peri/lps.
  void sum_as_lps() const;
  // The weighted volume of every local and ghost atom, for one pass (a pair style's step);
  // send_weighted_volume() sends the local values to the ghosts (collective).
  const double *weighted_volumes() const;
  void send_weighted_volume() const;
  // Stops with an error naming `style` when an intact entry names an atom at another reference
  // distance than the bond's length: the atom IDs were renumbered after the families were built
  // (delete_atoms with compress yes, reset_atoms id), and every bond would join the wrong atoms.
  // Collective; call once the families are built.
  void check_ids(const char *style) const;
  // The families for a style's setup: built now when they are not yet (the first run, where
  // PERI's bond fix builds them after the style's own setup), then check_ids(style). Collective.
  void prepare(int vflag, const char *style);

 private:
  PeriBonds(LAMMPS_NS::LAMMPS *lmp, LAMMPS_NS::FixPeriNeigh *fix) : lmp_(lmp), fix_(fix) {}
  int map(LAMMPS_NS::tagint tag) const;
  LAMMPS_NS::LAMMPS *lmp_;
  LAMMPS_NS::FixPeriNeigh *fix_;
};

// The per-type-pair coefficients of pair_style peri/pmb and the styles derived from it
// (peri/pmb/omp, peri/pmb/fast); all null when `pair` is not one of them.
struct PmbCoeffs {
  double **kspring = nullptr;    // micromodulus c
  double **cut = nullptr;        // horizon delta
  double **s00 = nullptr;        // critical stretch
  double **alpha = nullptr;
};
PmbCoeffs pmb_coeffs(LAMMPS_NS::Pair *pair);

// The pair style is one of PERI's state-based ones (peri/lps, peri/lps/omp, peri/ves, peri/eps):
// a weighted volume and a dilatation per atom, kept in PERI's bond fix.
bool state_based(LAMMPS_NS::Pair *pair);

// The per-type-pair coefficients of pair_style peri/lps (and peri/lps/omp); all null when `pair`
// is not one of them (peri/ves and peri/eps add viscous and plastic parts to its force).
struct LpsCoeffs {
  double **bulk = nullptr;     // bulk modulus K
  double **shear = nullptr;    // shear modulus G
  double **cut = nullptr;      // horizon delta
  double **s00 = nullptr;      // critical stretch
  double **alpha = nullptr;
};
LpsCoeffs lps_coeffs(LAMMPS_NS::Pair *pair);

// For a peri/pmb pair style's init_style: the PERI_NEIGH fix, added on the first init as the
// host's peri/pmb does (and recorded in the pair where the host keeps it); errors when missing.
void init_peri_neigh(LAMMPS_NS::LAMMPS *lmp, LAMMPS_NS::Pair *pmb);

// For a pair style's init_style (instance_me: the pair's): its perpetual half neighbour list (id 0),
// cut at `cutoff` (without the skin) when cutoff > 0, else the default one of the pair cutoff.
// Returns whether the host will cut it there. 4Jul2026 drops a custom cutoff that is the smallest
// of all requests: the adapter then adds an occasional list (id 1, never built) of a shorter one
// so that the short list stays; 4Feb2025 drops every custom cutoff below the pair's (false: the
// list holds the pairs within the pair cutoff). The pair's init_list must keep the list of id 0
// only (pericrack::keep_list).
bool request_pair_list(LAMMPS_NS::LAMMPS *lmp, LAMMPS_NS::Pair *pair, int instance_me, double cutoff);
inline bool keep_list(int id) { return id == 0; }

// Sends a fix's (a pair's) per-atom values to the ghost atoms (its pack/unpack_forward_comm).
// Collective.
void forward_comm(LAMMPS_NS::LAMMPS *lmp, LAMMPS_NS::Fix *fix);
void forward_comm(LAMMPS_NS::LAMMPS *lmp, LAMMPS_NS::Pair *pair);

// The region of that ID, nullptr when none.
LAMMPS_NS::Region *find_region(LAMMPS_NS::LAMMPS *lmp, const std::string &id);

// Per-atom minimum bond stretch of the previous step (atom->smin) on hosts with the smin rule,
// nullptr elsewhere.
double *atom_smin(LAMMPS_NS::Atom *atom);

// The minimum image convention of the host's Domain for a difference vector.
inline void minimum_image(LAMMPS_NS::Domain *domain, double &dx, double &dy, double &dz)
{
#if PERICRACK_HOST_MINIMG_FLERR
  static const std::string file(__FILE__);
  domain->minimum_image(file, __LINE__, dx, dy, dz);
#else
  domain->minimum_image(dx, dy, dz);
#endif
}

}    // namespace pericrack

#endif
