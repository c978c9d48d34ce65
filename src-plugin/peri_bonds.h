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
class FixPeriNeigh;
class Pair;
class Region;
}    // namespace LAMMPS_NS

namespace pericrack {

// The host's version date (YYYYMMDD).
constexpr int host_date = PERICRACK_LAMMPS_DATE;
// True when the host's peri/pmb breaks bonds by the per-atom minimum stretch rule (see above).
constexpr bool host_smin_rule = PERICRACK_HOST_SMIN_RULE;

class PeriBonds {
 public:
  // Finds the PERI_NEIGH fix that the peri pair styles add during init(); nullptr when absent.
  static PeriBonds find(LAMMPS_NS::LAMMPS *lmp);

  PeriBonds() : lmp_(nullptr), fix_(nullptr) {}
  bool valid() const { return fix_ != nullptr; }
  bool built() const;                     // bond families exist (first run set up, or restart)
  void build(int vflag);                  // build them now, as FixPeriNeigh::setup() would
  int *npartner() const;                  // per local atom
  LAMMPS_NS::tagint **partner() const;    // global IDs, 0 = broken
  double **r0() const;                    // reference bond lengths
  double *vinter() const;                 // sum of partner volumes (denominator of damage/atom)
  int maxpartner() const;
  // Sum of the volumes of atom i's intact partners (the numerator of damage/atom).
  double intact_volume(int i) const;
  // Number of atom i's intact partner entries (a count over the row without exits, which the
  // compiler vectorises; npartner()[i] when none is broken).
  int intact_count(int i) const;

 private:
  PeriBonds(LAMMPS_NS::LAMMPS *lmp, LAMMPS_NS::FixPeriNeigh *fix) : lmp_(lmp), fix_(fix) {}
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
