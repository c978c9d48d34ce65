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
  long long checks = 0;    // crack-to-crack compatibility checks made
  std::string error;    // non-empty when the population could not be placed
};

// Bounds on the work of one population, so that a mistyped count or attempts fails (at once or
// within seconds) instead of running for hours: at most this many micro-cracks, this many
// candidate draws (0.02-2 us each; the default of 1000 per crack is capped at it), and this many
// crack-to-crack checks (about 0.3 us each; the work of a draw grows with the cracks already
// placed near it). The same on every MPI rank: counts, no clock.
constexpr long POPULATION_MAX_COUNT = 1000000;
constexpr long POPULATION_MAX_ATTEMPTS = 5000000;
constexpr long long POPULATION_MAX_CHECKS = 10000000;

// Most segments of length >= len_lo that fit at pairwise xy distance >= spacing > 0 with their
// centres in the spec's xy box: their open spacing/2 neighbourhoods (area L s + pi s^2 / 4 each)
// are disjoint and lie in the box grown by (len_hi + spacing) / 2 on every side. A rigorous upper
// bound (random placement jams well below it); infinite when spacing is 0.
double population_capacity(const PopulationSpec &spec);

// Empty when the spec asks for bounded, possible work with finite values; else why not, naming
// the keyword (count, attempts, length, angle, z, spacing) as fix peri/precut random spells it.
std::string population_bounds_error(const PopulationSpec &spec);

// existing: cracks already defined (checked for crossing and spacing); not modified.
// Checks population_bounds_error first (res.error, no attempt made).
PopulationResult place_population(const PopulationSpec &spec, const std::vector<CrackRect> &existing,
                                  const PointTest &inside, const PointTest &excluded);

// Area of the region's xy section at height z, on a grid of n x n samples of the box.
double region_area_2d(const PopulationSpec &spec, const PointTest &inside, double z, int n = 1000);

}    // namespace pericrack

#endif
