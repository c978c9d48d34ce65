// Seeded random populations of through-thickness micro-cracks (2-D segments extruded in z).
// Pure and deterministic: every MPI rank draws the same population from the same seed.
#ifndef PERICRACK_CRACK_POPULATION_H
#define PERICRACK_CRACK_POPULATION_H

#include "geometry/crack_rect.h"

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace pericrack {

// splitmix64: tiny, portable, and identical on every platform (std:: distributions are not).
class SplitMix64 {
 public:
  explicit SplitMix64(uint64_t seed) : s_(seed) {}
  uint64_t next();
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }    // [0,1)
  double uniform(double a, double b) { return a + (b - a) * uniform(); }

 private:
  uint64_t s_;
};

struct PopulationSpec {
  long count = 0;
  double len_lo = 0.0, len_hi = 0.0;    // segment length range (equal: fixed length)
  double ang_lo = 0.0, ang_hi = 180.0;  // orientation range in degrees from +x
  double zlo = 0.0, zhi = 0.0;          // extrusion
  double spacing = 0.0;                 // minimum xy distance to any other segment crack
  bool allow_crossing = false;          // when false, no shared point with any other crack
  uint64_t seed = 1;
  long max_attempts = 0;                // 0: 1000 per crack
  double box_lo[2] = {0, 0}, box_hi[2] = {0, 0};    // xy box enclosing the region
};

// inside(x,y,z): centre candidate lies in the population's region;
// excluded(x,y,z): point lies in an exclusion region.
using PointTest = std::function<bool(double, double, double)>;

struct PopulationResult {
  std::vector<CrackRect> cracks;
  long attempts = 0;
  std::string error;    // non-empty when the population could not be placed
};

// existing: cracks already defined (checked for crossing and spacing); not modified.
PopulationResult place_population(const PopulationSpec &spec, const std::vector<CrackRect> &existing,
                                  const PointTest &inside, const PointTest &excluded);

// Area of the region's xy section at height z, on a grid of n x n samples of the box.
double region_area_2d(const PopulationSpec &spec, const PointTest &inside, double z, int n = 1000);

}    // namespace pericrack

#endif
