// The bond cache of pair_style peri/pmb/fast (the path where the lattice grid does not apply):
// from PERI's partner rows, the bonds each local atom evaluates, between two re-neighbourings.
// No LAMMPS headers (the atom map comes in as a function): unit-tested in
// tests/unit/test_fastpair.cpp on synthetic partner rows.
#ifndef PERICRACK_FASTPAIR_BOND_CACHE_H
#define PERICRACK_FASTPAIR_BOND_CACHE_H

#include <algorithm>
#include <cstdint>
#include <vector>

namespace pericrack {
namespace fastpair {

constexpr int BOTH = 1 << 30;    // flag bit in a cache entry: apply the bond to both ends
constexpr int JMASK = BOTH - 1;

// order-independent fingerprint of the bond (a, b): equal sums over the halves seen from the
// lower and from the higher index mean the local-local bonds are intact on both sides
inline uint64_t bond_hash(uint64_t a, uint64_t b)
{
  uint64_t z = a * 0x9E3779B97F4A7C15ULL ^ b;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

// For local atom i the bonds it evaluates are slots 0 .. off[i+1] - off[i] - 1 of its partner row;
// ent[off[i] + k] = index of the other end of slot k, | BOTH when both halves are evaluated here.
struct BondCache {
  std::vector<int> off, ent;
  long reordered = 0;    // rows reordered (counted over builds; the caller resets it)
};

// One pass over the partner rows: drops partners this rank cannot see (peri/pmb does the same
// in compute), classifies each intact bond, and records the bonds each atom evaluates. Those sit
// first in its partner row, by increasing index of the other end (slot k of atom i pairs with
// entry off[i] + k): a step then reads only those cache lines of the partner and r0 rows, and
// walks x and f upwards. The order of a partner row has no meaning to PERI (a set of IDs), only
// to the rounding of sums over it such as damage/atom. Rows already in that order (every rebuild
// but the first, unless atoms were re-indexed) are only read. With assume_symmetric, returns
// false if some local-local bond turns out intact on one side only.
// Tag: LAMMPS' tagint; map(tag): local or ghost index of an atom ID, -1 when this rank does not
// see it. Partner entries of atoms not seen are set to 0 (as peri/pmb does).
template <class Tag, class Rows, class Map>
bool build_bond_cache(int nlocal, const Tag *tag, const Rows &rows, int maxpartner, Map map, bool assume_symmetric,
                      BondCache &cache)
{
  std::vector<int> &off = cache.off;
  std::vector<int> &ent = cache.ent;
  off.resize(nlocal + 1);

  auto intact_at = [&](int j, Tag t) {
    for (int s = 0; s < rows.size(j); s++)
      if (rows.tag(j, s) == t) return true;
    return false;
  };
  // -1: evaluated from the other end; 0: this half only; BOTH: both halves here
  auto classify = [&](int i, int j) -> int {
    if (j >= nlocal || j == i) return 0;
    if (assume_symmetric) return j > i ? BOTH : -1;
    // a bond cut on one side only is evaluated on its intact side, as peri/pmb does
    const bool other = intact_at(j, tag[i]);
    if (j > i) return other ? BOTH : 0;
    return other ? -1 : 0;
  };

  struct Slot {
    int ent;
    Tag tag;
    double r0;
  };
  std::vector<Slot> own, rest;
  uint64_t hfwd = 0, hrev = 0;
  size_t e = 0;
  if (ent.size() < ent.capacity()) ent.resize(ent.capacity());
  for (int i = 0; i < nlocal; i++) {
    off[i] = static_cast<int>(e);
    const int n = rows.size(i);
    if (ent.size() < e + n) ent.resize(std::max(e + n, ent.size() + ent.size() / 4));
    bool ordered = true, seen_rest = false;
    int prev = -1;
    for (int s = 0; s < n; s++) {
      const Tag t = rows.tag(i, s);
      int j = -1;
      if (t != 0) {
        j = map(t);
        if (j < 0) rows.break_entry(i, s);
      }
      if (j < 0) {
        seen_rest = true;
        continue;
      }
      if (j < nlocal && j > i) hfwd += bond_hash(tag[i], tag[j]);
      else if (j < nlocal && j < i) hrev += bond_hash(tag[j], tag[i]);
      const int c = classify(i, j);
      if (c < 0) {
        seen_rest = true;
        continue;
      }
      if (seen_rest || j <= prev) ordered = false;
      prev = j;
      ent[e++] = j | c;
    }
    if (ordered) continue;
    cache.reordered++;
    // reorder the row: evaluated bonds first, by index of the other end
    own.clear();
    rest.clear();
    for (int s = 0; s < n; s++) {
      const Tag t = rows.tag(i, s);
      const int c = t == 0 ? -1 : classify(i, map(t));
      if (c >= 0) own.push_back({map(t) | c, t, rows.length(i, s)});
      else rest.push_back({0, t, rows.length(i, s)});
    }
    std::sort(own.begin(), own.end(),
              [](const Slot &a, const Slot &b) { return (a.ent & JMASK) < (b.ent & JMASK); });
    int s = 0;
    for (const Slot &o : own) {
      ent[off[i] + s] = o.ent;
      rows.set_entry(i, s++, o.tag, o.r0);
    }
    for (const Slot &o : rest) rows.set_entry(i, s++, o.tag, o.r0);
  }
  off[nlocal] = static_cast<int>(e);
  // sized to what is used plus one row, so that the next pass over the same bonds fits without
  // reallocating (memory_usage reports the capacity)
  const size_t want = e + std::max(1, maxpartner);
  if (want > ent.capacity() || want < ent.capacity() * 9 / 10) {
    std::vector<int> tight(want);
    std::copy(ent.begin(), ent.begin() + e, tight.begin());
    ent.swap(tight);
  }
  return !assume_symmetric || hfwd == hrev;
}

}    // namespace fastpair
}    // namespace pericrack

#endif
