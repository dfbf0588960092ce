// SPH-DI support neighbor list: the pairs against a brute-force search, with and
// without a mask (the gas of fix disph/h's group: other atoms get no pairs and are
// nobody's neighbor), built by one or several threads (the same list, pair by pair),
// and with the rows searched on demand (bin, then build_rows: the rows of an eager
// build, entry by entry, also for atoms that moved since the epoch).
#include "sphdi_neighbors.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <random>
#include <set>
#include <vector>

namespace {

struct Points {
  std::vector<double> storage;
  std::vector<double *> rows;
  std::vector<double> radius;
  std::vector<int> mask;
};

Points random_points(int n, unsigned seed)
{
  Points p;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> pos(0.0, 10.0), rad(0.8, 2.0);
  p.storage.resize(3 * n);
  for (auto &v : p.storage) v = pos(rng);
  for (int i = 0; i < n; i++) {
    p.rows.push_back(p.storage.data() + 3 * i);
    p.radius.push_back(rad(rng));
    p.mask.push_back(i % 3 == 0 ? 2 : 1);    // bit 1: every third atom is not gas
  }
  return p;
}

// pairs (i, j != i) of members with r < max(R_i, R_j) + skin
std::set<int> brute_force(const Points &p, int i, double skin, bool masked)
{
  std::set<int> out;
  auto member = [&](int j) {
    return !masked || (p.mask[j] & 1);
  };
  if (!member(i)) return out;
  for (int j = 0; j < static_cast<int>(p.rows.size()); j++) {
    if (j == i || !member(j)) continue;
    double d2 = 0.0;
    for (int k = 0; k < 3; k++) d2 += (p.rows[i][k] - p.rows[j][k]) * (p.rows[i][k] - p.rows[j][k]);
    const double cut = std::max(p.radius[i], p.radius[j]) + skin;
    if (d2 < cut * cut) out.insert(j);
  }
  return out;
}

void expect_pairs(bool masked, int nthreads = 1)
{
  const int n = 400, nlocal = 300;    // the last 100 stand for ghost atoms
  const double skin = 0.3;
  Points p          = random_points(n, 7);
  SPHDI::SupportNeighborList list;
  list.build(p.rows.data(), p.radius.data(), nlocal, n, 3, skin, masked ? p.mask.data() : nullptr,
             1, nthreads);
  long long total = 0;
  for (int i = 0; i < nlocal; i++) {
    std::set<int> got(list.neighbors(i), list.neighbors(i) + list.count(i));
    EXPECT_EQ(static_cast<int>(got.size()), list.count(i)) << "duplicate neighbors of " << i;
    EXPECT_EQ(got, brute_force(p, i, skin, masked)) << "atom " << i;
    total += list.count(i);
  }
  EXPECT_GT(total, 2 * nlocal);    // a real test: several pairs per atom
}

}    // namespace

TEST(SupportNeighborList, AllAtomsMatchBruteForce)
{
  expect_pairs(false);
}

TEST(SupportNeighborList, MaskedAtomsHaveNoPairsAndAreNoNeighbors)
{
  expect_pairs(true);
}

TEST(SupportNeighborList, ThreadedBuildMatchesBruteForce)
{
  expect_pairs(false, 3);
  expect_pairs(true, 2);
}

// the pairs of every atom in the same order for 1, 2 and 3 threads (the sums over
// them then agree to the bit); radii over a factor 2.5 give several levels, so
// searches of fine and coarse grids of other levels are part of it
TEST(SupportNeighborList, ThreadsGiveTheSameListInTheSameOrder)
{
  const int n = 2000, nlocal = 1500;
  Points p = random_points(n, 13);
  SPHDI::SupportNeighborList one;
  one.build(p.rows.data(), p.radius.data(), nlocal, n, 3, 0.2, nullptr, 0, 1);
  for (int nthreads : {2, 3}) {
    SPHDI::SupportNeighborList many;
    many.build(p.rows.data(), p.radius.data(), nlocal, n, 3, 0.2, nullptr, 0, nthreads);
    ASSERT_EQ(one.size(), many.size()) << nthreads << " threads";
    for (int i = 0; i < nlocal; i++) {
      ASSERT_EQ(one.count(i), many.count(i)) << "atom " << i;
      for (int k = 0; k < one.count(i); k++)
        ASSERT_EQ(one.neighbors(i)[k], many.neighbors(i)[k]) << "atom " << i << " entry " << k;
    }
  }
  EXPECT_GT(one.size(), 10LL * nlocal);
}

namespace {

// atoms moving with random velocities while their supports H = 2h grow or shrink:
// the list is built once with R = H (1 + margin) and kept while the Verlet-skin
// test of sphdi_neighbors.h holds (max_k H_k - R_k + |d_k|, plus max_k |d_k|, at
// most the skin); at every step each owned atom's list must hold every j with
// r < max(H_i, H_j) and every j within its complete_radius
struct Moving {
  Points p;
  std::vector<double> velocity, support, growth;
};

Moving moving_points(int n, unsigned seed)
{
  Moving m{random_points(n, seed), {}, {}, {}};
  std::mt19937 rng(seed + 1);
  std::normal_distribution<double> vel(0.0, 0.01);
  std::uniform_real_distribution<double> grow(-0.004, 0.006);
  for (int k = 0; k < 3 * n; k++) m.velocity.push_back(vel(rng));
  for (int i = 0; i < n; i++) {
    m.support.push_back(m.p.radius[i]);
    m.growth.push_back(grow(rng));    // relative change of H per step
  }
  return m;
}

double distance(const Points &p, int i, int j)
{
  double d2 = 0.0;
  for (int k = 0; k < 3; k++) d2 += (p.rows[i][k] - p.rows[j][k]) * (p.rows[i][k] - p.rows[j][k]);
  return std::sqrt(d2);
}

}    // namespace

namespace {

// the rows asked for in rounds of random subsets (some asked for again), built by
// `nthreads` threads, while the atoms move away from the positions of the epoch
void expect_lazy_rows_equal_eager(bool masked, int nthreads)
{
  const int n = 2000, nlocal = 1500;
  Points p        = random_points(n, 17);
  const int *mask = masked ? p.mask.data() : nullptr;
  SPHDI::SupportNeighborList eager, lazy;
  eager.build(p.rows.data(), p.radius.data(), nlocal, n, 3, 0.2, mask, 1, 1);
  lazy.bin(p.rows.data(), p.radius.data(), nlocal, n, 3, 0.2, mask, 1, nthreads);
  for (int i = 0; i < nlocal; i++)    // outside the mask: the empty row at once
    ASSERT_EQ(lazy.has_row(i), masked && !(p.mask[i] & 1)) << "atom " << i;
  std::mt19937 rng(5);
  std::vector<int> order(nlocal);
  std::iota(order.begin(), order.end(), 0);
  std::shuffle(order.begin(), order.end(), rng);
  int asked = 0;
  for (int round = 0; asked < nlocal; round++) {
    const int take = std::min(nlocal - asked, 37 + 150 * round);
    std::vector<int> atoms(order.begin() + asked, order.begin() + asked + take);
    if (asked > 0) atoms.push_back(order[0]);    // a row it has already
    std::sort(atoms.begin(), atoms.end());
    lazy.build_rows(atoms.data(), static_cast<int>(atoms.size()), nthreads);
    asked += take;
    for (double &v : p.storage) v += 0.01 * ((&v - p.storage.data()) % 7 - 3);    // they move
  }
  ASSERT_EQ(lazy.size(), eager.size());
  ASSERT_EQ(lazy.rows(), eager.rows());
  for (int i = 0; i < nlocal; i++) {
    ASSERT_TRUE(lazy.has_row(i));
    ASSERT_EQ(lazy.count(i), eager.count(i)) << "atom " << i;
    ASSERT_EQ(lazy.forward_count(i), eager.forward_count(i)) << "atom " << i;
    for (int k = 0; k < eager.count(i); k++)
      ASSERT_EQ(lazy.neighbors(i)[k], eager.neighbors(i)[k]) << "atom " << i << " entry " << k;
  }
  EXPECT_GT(eager.size(), 10LL * nlocal / (masked ? 3 : 1));
  // a new epoch forgets the rows
  lazy.bin(p.rows.data(), p.radius.data(), nlocal, n, 3, 0.2, mask, 1, nthreads);
  EXPECT_EQ(lazy.rows(), 0);
  EXPECT_FALSE(lazy.has_row(1));
}

}    // namespace

TEST(SupportNeighborList, RowsOnDemandAreTheRowsOfTheEagerBuild)
{
  expect_lazy_rows_equal_eager(false, 1);
  expect_lazy_rows_equal_eager(true, 1);
  expect_lazy_rows_equal_eager(false, 2);
  expect_lazy_rows_equal_eager(true, 3);
}

namespace {

// the list kept while the skin test holds; with rows on demand it is binned at each
// epoch and at every step only the rows of a random third of the owned atoms (the
// active ones) are asked for and checked (the others' would be searched late)
void expect_no_missed_pair(bool on_demand, unsigned seed)
{
  const int n = 300, nlocal = 200, steps = 100;
  const double skin = 0.3, margin = 0.05;
  Moving m = moving_points(n, seed);
  SPHDI::SupportNeighborList list, stale;    // stale: the first list, never rebuilt
  std::vector<double> built_x, radius(n);
  auto build = [&] {
    for (int j = 0; j < n; j++) radius[j] = m.support[j] * (1.0 + margin);
    if (on_demand)
      list.bin(m.p.rows.data(), radius.data(), nlocal, n, 3, skin, nullptr, 0, 2);
    else
      list.build(m.p.rows.data(), radius.data(), nlocal, n, 3, skin, nullptr, 0, 2);
    built_x = m.p.storage;
  };
  build();
  stale.build(m.p.rows.data(), radius.data(), nlocal, n, 3, skin);
  std::mt19937 rng(3);
  int builds = 1, checked_pairs = 0, missed_by_stale = 0, late_rows = 0;
  for (int step = 0; step < steps; step++) {
    for (int k = 0; k < 3 * n; k++) m.p.storage[k] += m.velocity[k];
    for (int i = 0; i < n; i++) m.support[i] *= 1.0 + m.growth[i];
    // the test, over all atoms (the "ghosts" here move on their own)
    double max_d = 0.0, max_excess = -1e300;
    std::vector<double> d(n);
    for (int j = 0; j < n; j++) {
      double d2 = 0.0;
      for (int k = 0; k < 3; k++)
        d2 += (m.p.storage[3 * j + k] - built_x[3 * j + k]) *
              (m.p.storage[3 * j + k] - built_x[3 * j + k]);
      d[j]       = std::sqrt(d2);
      max_d      = std::max(max_d, d[j]);
      max_excess = std::max(max_excess, m.support[j] - radius[j] + d[j]);
    }
    for (int i = 0; i < nlocal; i++)
      ASSERT_NEAR(list.displacement(i, m.p.rows.data()), d[i], 1e-12);
    const bool expired = max_excess + max_d > skin;
    if (expired) {
      build();
      builds++;
      std::fill(d.begin(), d.end(), 0.0);
      max_d = 0.0;
    }
    std::vector<int> checked;
    for (int i = 0; i < nlocal; i++)
      if (!on_demand || rng() % 3 == 0) checked.push_back(i);
    if (on_demand) {
      for (int i : checked) late_rows += !list.has_row(i) && max_d > 0.0;
      list.build_rows(checked.data(), static_cast<int>(checked.size()), 2);
    }
    for (int i : checked) {
      std::set<int> have(list.neighbors(i), list.neighbors(i) + list.count(i));
      std::set<int> have_stale(stale.neighbors(i), stale.neighbors(i) + stale.count(i));
      const double complete = list.complete_radius(i, d[i], max_d);
      EXPECT_GE(complete, m.support[i]) << "atom " << i << " step " << step;
      for (int j = 0; j < n; j++) {
        if (j == i) continue;
        const double r = distance(m.p, i, j);
        if (r < std::max(m.support[i], m.support[j]) || r < complete) {
          EXPECT_TRUE(have.count(j)) << "pair " << i << " " << j << " missed at step " << step;
          checked_pairs++;
        }
        if (r < std::max(m.support[i], m.support[j]) && !have_stale.count(j)) missed_by_stale++;
      }
    }
  }
  // the list was kept over several steps and did expire, and the motion is large
  // enough that a list never rebuilt misses pairs (the check can fail); on demand,
  // many rows were searched after their atoms had moved
  EXPECT_LT(builds, steps / 4);
  EXPECT_GT(builds, 3);
  EXPECT_GT(missed_by_stale, on_demand ? 30 : 100);
  EXPECT_GT(checked_pairs, steps * nlocal / (on_demand ? 3 : 1));
  if (on_demand) EXPECT_GT(late_rows, nlocal);
}

}    // namespace

TEST(SupportNeighborList, ReusedListMissesNoPairWhileTheSkinTestHolds)
{
  expect_no_missed_pair(false, 11);
}

// rows on demand: each row searched from the positions of the epoch, late
TEST(SupportNeighborList, RowsOnDemandMissNoPairWhileTheSkinTestHolds)
{
  expect_no_missed_pair(true, 23);
}

#ifndef NDEBUG
// a row not searched in this epoch is not read (a debug build's assert)
TEST(SupportNeighborListDeathTest, ARowOfNoEpochIsNotRead)
{
  Points p = random_points(1000, 3);
  SPHDI::SupportNeighborList list;
  list.bin(p.rows.data(), p.radius.data(), 800, 1000, 3, 0.2);
  const int atom = 5;
  list.build_rows(&atom, 1);
  EXPECT_GT(list.count(atom), 0);
  EXPECT_DEATH(list.neighbors(6), "has_row");
}
#endif
