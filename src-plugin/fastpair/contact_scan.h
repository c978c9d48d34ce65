// The contact candidates of pair_style peri/pmb/fast, scanned for the pairs that may be in
// contact this step: per candidate (i, j) the squared distance against its reach, a float bound
// from the reference positions (fastpair/pmb_bond.h, contact_reach_rsq). Almost no pair is in
// contact, so the pair style runs the contact force only on the pairs this scan returns.
// No LAMMPS headers: tests/unit/test_fastpair.cpp checks it against the scalar test.
#ifndef PERICRACK_FASTPAIR_CONTACT_SCAN_H
#define PERICRACK_FASTPAIR_CONTACT_SCAN_H

#include <vector>

namespace pericrack {
namespace fastpair {

struct ContactCandidates {
  int n = 0;                        // atoms with candidates (the list's ilist order)
  const int *atom = nullptr;        // per atom: its index into the positions
  const int *off = nullptr;         // n + 1 offsets into the candidates
  const int *j = nullptr;           // per candidate: the partner's list entry
  int jmask = ~0;                   // the entry's bits that are the partner's index
  const float *reach = nullptr;     // per candidate: the squared reach
  const double *x = nullptr;        // positions, 3 per atom, contiguous
  long natoms = 0;                  // atoms in x (the vector scan needs 3 natoms below 2^31)
};

// Appends to hits (in candidate order) every candidate k whose squared distance
// r^2 = dx * dx + dy * dy + dz * dz (dx = x_i - x_j, in this order of operations) is not at or
// above its reach: the pairs that the scalar test `if (rsq >= reach[k]) skip` keeps, NaN included.
// Vectorised (AVX-512) where the CPU has it, else the scalar test.
void contact_scan(const ContactCandidates &c, std::vector<int> &hits);

}    // namespace fastpair
}    // namespace pericrack

#endif
