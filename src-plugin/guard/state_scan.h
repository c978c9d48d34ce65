/* The run guard's scan of the atom state: whether every position, velocity and force is finite,
   and the largest squared speed in a group, in one pass over the arrays. */
#ifndef PERICRACK_GUARD_STATE_SCAN_H
#define PERICRACK_GUARD_STATE_SCAN_H

namespace pericrack {

struct StateScan {
  bool finite = true;    // every component of x, v and f of the n atoms is finite
  double v2max = 0.0;    // the largest |v|^2 among the atoms whose mask has groupbit (0: none)
};

// x, v and f hold 3 components per atom (LAMMPS' contiguous per-atom rows). Both results are exact
// in any order (an OR of exponent tests and a maximum), so the pass vectorises without changing
// them. A non-finite v2 (an overflowing speed of finite components) counts in v2max.
StateScan scan_state(const double *x, const double *v, const double *f, const int *mask, int groupbit,
                     int n);

}    // namespace pericrack

#endif
