// The spatial index must never lose a crack that can cut a bond: compare with all-pairs.
#include "geometry/crack_grid.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

using namespace pericrack;

TEST(CrackGrid, SameCutsAsAllPairs)
{
  std::mt19937 gen(3);
  std::uniform_real_distribution<double> pos(0, 10), dir(-1, 1), len(0.2, 3);
  std::vector<CrackRect> cracks;
  for (int c = 0; c < 300; c++) {
    CrackRect k;
    Vec3 n(dir(gen), dir(gen), dir(gen)), r(dir(gen), dir(gen), dir(gen));
    if (make_plane(Vec3(pos(gen), pos(gen), pos(gen)), n, cross(n, r), len(gen), len(gen), k).empty())
      cracks.push_back(k);
  }
  const double reach = 0.7;
  CrackGrid grid(cracks, Vec3(0, 0, 0), Vec3(10, 10, 10), reach, 4096);
  EXPECT_LE(grid.ncells(), 4096);
  std::uniform_real_distribution<double> step(-reach / std::sqrt(3.0), reach / std::sqrt(3.0));
  long cut_pairs = 0;
  for (int b = 0; b < 20000; b++) {
    const Vec3 p(pos(gen), pos(gen), pos(gen)), q(p.x + step(gen), p.y + step(gen), p.z + step(gen));
    std::vector<int> brute, fast;
    for (size_t c = 0; c < cracks.size(); c++)
      if (cuts(cracks[c], p, q)) brute.push_back(static_cast<int>(c));
    const int *first;
    int count;
    grid.candidates(p, first, count);
    for (int k = 0; k < count; k++)
      if (cuts(cracks[first[k]], p, q)) fast.push_back(first[k]);
    std::sort(fast.begin(), fast.end());
    EXPECT_EQ(brute, fast);
    cut_pairs += static_cast<long>(brute.size());
  }
  EXPECT_GT(cut_pairs, 500);    // the comparison saw many cuts
}

TEST(CrackGrid, OutsideBoxHasNoCandidates)
{
  std::vector<CrackRect> cracks(1);
  ASSERT_EQ(make_segment(0, 0, 1, 0, 0, 1, cracks[0]), "");
  CrackGrid grid(cracks, Vec3(0, 0, 0), Vec3(1, 1, 1), 0.1);
  const int *first;
  int count;
  grid.candidates(Vec3(5, 5, 5), first, count);
  EXPECT_EQ(count, 0);
  grid.candidates(Vec3(0.5, 0.05, 0.5), first, count);
  EXPECT_EQ(count, 1);
}
