#include "geometry/crack_population.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <unordered_map>

namespace pericrack {

uint64_t SplitMix64::next()
{
  uint64_t z = (s_ += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

namespace {

bool z_overlap(const CrackRect &a, const CrackRect &b)
{
  return a.lo().z <= b.hi().z && b.lo().z <= a.hi().z;
}

// Is the candidate compatible with one existing crack?
bool compatible(const PopulationSpec &spec, const CrackRect &cand, const CrackRect &other)
{
  if (other.is_segment && z_overlap(cand, other)) {
    const double d = segment_distance_2d(cand.seg(), other.seg());
    if (d < spec.spacing) return false;
    if (!spec.allow_crossing && d == 0.0) return false;
    return true;
  }
  return spec.allow_crossing || !rects_intersect(cand, other);
}

// Placed segments hashed by the xy cell of their centre; cells are one longest-reach wide, so
// any segment within `spacing` of a candidate sits in the 3 x 3 cells around it.
class CentreHash {
 public:
  explicit CentreHash(double cell) : cell_(cell) {}
  void add(const CrackRect &k, int id) { map_[key(cx(k), cy(k))].push_back(id); }
  template <class F> bool all_near(const CrackRect &k, F ok) const
  {
    const long ix = cx(k), iy = cy(k);
    for (long dx = -1; dx <= 1; dx++)
      for (long dy = -1; dy <= 1; dy++) {
        auto it = map_.find(key(ix + dx, iy + dy));
        if (it == map_.end()) continue;
        for (int id : it->second)
          if (!ok(id)) return false;
      }
    return true;
  }

 private:
  long cx(const CrackRect &k) const { return static_cast<long>(std::floor(k.c.x / cell_)); }
  long cy(const CrackRect &k) const { return static_cast<long>(std::floor(k.c.y / cell_)); }
  // cell indices are negative left of / below the origin: shift them as unsigned (a left shift of a
  // negative signed value is undefined behaviour)
  static uint64_t key(long x, long y)
  {
    return (static_cast<uint64_t>(x) << 32) ^ (static_cast<uint64_t>(y) & 0xffffffffULL);
  }
  double cell_;
  std::unordered_map<uint64_t, std::vector<int>> map_;
};

}    // namespace

double population_capacity(const PopulationSpec &spec)
{
  const double s = spec.spacing;
  if (!(s > 0.0)) return std::numeric_limits<double>::infinity();
  const double grow = spec.len_hi + s;
  const double w = spec.box_hi[0] - spec.box_lo[0] + grow, h = spec.box_hi[1] - spec.box_lo[1] + grow;
  return w * h / (spec.len_lo * s + 0.25 * std::acos(-1.0) * s * s);
}

std::string population_bounds_error(const PopulationSpec &spec)
{
  const std::string count = std::to_string(spec.count);
  if (spec.count <= 0) return "count " + count + " must be positive";
  // 1e400 reads as inf: such a value gives no candidate at all
  const double values[] = {spec.len_lo, spec.len_hi, spec.ang_lo, spec.ang_hi, spec.zlo, spec.zhi, spec.spacing};
  const char *names[] = {"length", "length", "angle", "angle", "z", "z", "spacing"};
  for (int k = 0; k < 7; k++)
    if (!std::isfinite(values[k])) return std::string(names[k]) + " value is not finite";
  if (spec.count > POPULATION_MAX_COUNT)
    return "count " + count + " is above the most micro-cracks one population may have, " +
        std::to_string(POPULATION_MAX_COUNT) + " (split it into several random keywords)";
  if (spec.max_attempts > POPULATION_MAX_ATTEMPTS)
    return "attempts " + std::to_string(spec.max_attempts) + " is above the cap of " +
        std::to_string(POPULATION_MAX_ATTEMPTS) + " candidate draws per population";
  if (spec.max_attempts > 0 && spec.max_attempts < spec.count)
    return "attempts " + std::to_string(spec.max_attempts) + " cannot place count " + count +
        " micro-cracks (one draw places at most one)";
  const double cap = population_capacity(spec);
  if (static_cast<double>(spec.count) > cap) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "%.6g", spec.spacing);
    return "count " + count + " cannot fit: at most " + std::to_string(static_cast<long>(cap)) +
        " micro-cracks of that length at spacing " + buf +
        " fit in the region's bounding box (lower the count or the spacing)";
  }
  return "";
}

PopulationResult place_population(const PopulationSpec &spec, const std::vector<CrackRect> &existing,
                                  const PointTest &inside, const PointTest &excluded)
{
  PopulationResult res;
  res.error = population_bounds_error(spec);
  if (!res.error.empty()) return res;
  SplitMix64 rng(spec.seed);
  const double zmid = 0.5 * (spec.zlo + spec.zhi);
  const long max_attempts = spec.max_attempts > 0 ? spec.max_attempts
                                                  : std::min(POPULATION_MAX_ATTEMPTS, 1000 * spec.count);
  CentreHash placed(std::max(spec.len_hi + spec.spacing, 1.0e-12));
  const double deg = std::acos(-1.0) / 180.0;

  // the work of an attempt grows with the cracks near the candidate: the pairwise checks count
  while (static_cast<long>(res.cracks.size()) < spec.count && res.attempts < max_attempts &&
         res.checks < POPULATION_MAX_CHECKS) {
    res.attempts++;
    // always draw all four numbers so one rejection does not shift the stream differently
    const double x = rng.uniform(spec.box_lo[0], spec.box_hi[0]);
    const double y = rng.uniform(spec.box_lo[1], spec.box_hi[1]);
    const double len = rng.uniform(spec.len_lo, spec.len_hi);
    const double ang = rng.uniform(spec.ang_lo, spec.ang_hi) * deg;
    if (!inside(x, y, zmid)) continue;
    const double hx = 0.5 * len * std::cos(ang), hy = 0.5 * len * std::sin(ang);
    CrackRect cand;
    if (!make_segment(x - hx, y - hy, x + hx, y + hy, spec.zlo, spec.zhi, cand).empty()) continue;

    bool ok = true;
    const int nsample = 64;    // exclusion regions are probed at 65 points along the segment
    for (int s = 0; s <= nsample && ok; s++) {
      const double t = static_cast<double>(s) / nsample;
      if (excluded(x - hx + 2 * t * hx, y - hy + 2 * t * hy, zmid)) ok = false;
    }
    auto check = [&](const CrackRect &other) {
      res.checks++;
      return compatible(spec, cand, other);
    };
    for (size_t e = 0; e < existing.size() && ok; e++) ok = check(existing[e]);
    if (ok) ok = placed.all_near(cand, [&](int id) { return check(res.cracks[id]); });
    if (!ok) continue;
    placed.add(cand, static_cast<int>(res.cracks.size()));
    res.cracks.push_back(cand);
  }
  if (static_cast<long>(res.cracks.size()) < spec.count && res.checks >= POPULATION_MAX_CHECKS) {
    res.error = "gave up after " + std::to_string(res.checks) +
        " crack-to-crack checks (the cap on the work of one population) with " +
        std::to_string(res.cracks.size()) + " of count " + std::to_string(spec.count) +
        " micro-cracks placed in " + std::to_string(res.attempts) +
        " attempts: " +
        (res.cracks.size() == static_cast<size_t>(res.attempts)
             ? std::string("every attempt succeeded, but the checks grow with the square of the count: "
                           "too many micro-cracks for one population (split it into several)")
             : std::string("too many or too crowded (lower the count, length or spacing)"));
    return res;
  }
  if (static_cast<long>(res.cracks.size()) < spec.count)
    res.error = "placed " + std::to_string(res.cracks.size()) + " of " + std::to_string(spec.count) +
        " micro-cracks in " + std::to_string(res.attempts) +
        (res.attempts >= POPULATION_MAX_ATTEMPTS ? " attempts, the cap (lower the count or spacing)"
                                                 : " attempts (lower the count or spacing, or raise attempts)");
  return res;
}

double region_area_2d(const PopulationSpec &spec, const PointTest &inside, double z, int n)
{
  const double dx = (spec.box_hi[0] - spec.box_lo[0]) / n, dy = (spec.box_hi[1] - spec.box_lo[1]) / n;
  long hits = 0;
  for (int i = 0; i < n; i++)
    for (int j = 0; j < n; j++)
      if (inside(spec.box_lo[0] + (i + 0.5) * dx, spec.box_lo[1] + (j + 0.5) * dy, z)) hits++;
  return hits * dx * dy;
}

}    // namespace pericrack
