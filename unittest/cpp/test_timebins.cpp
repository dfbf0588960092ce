// Unit tests of the individual-time-step arithmetic (src/SPH-DI/sphdi_timebins.h):
// the bins of given step limits, the exact integer timeline, the synchronisation
// rules, the limiter and the wake-up; and a schedule of particles on a ring through
// which a narrow region of small steps (a shock) travels, checked at every tick for
// the invariants the integrator relies on.
#include "sphdi_timebins.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

using SPHDI::IntTime;
using SPHDI::TimeBins;

TEST(TimeBins, StepLengths)
{
  const double dt_max = 0.3;
  for (int k = 0; k <= TimeBins::MAX_BIN; ++k) {
    EXPECT_EQ(TimeBins::ticks(k) << k, TimeBins::TICKS_PER_MAX);
    EXPECT_EQ(TimeBins::dt(k, dt_max), dt_max / std::pow(2.0, k));
    // the step in ticks converts back to the step in time exactly
    EXPECT_EQ(TimeBins::time_of(TimeBins::ticks(k), dt_max), TimeBins::dt(k, dt_max));
  }
}

TEST(TimeBins, BinOfAStepLimit)
{
  const TimeBins bins(10);
  const double dt_max = 1.0e-3;
  EXPECT_EQ(bins.bin_for(dt_max, dt_max), 0);
  EXPECT_EQ(bins.bin_for(5.0 * dt_max, dt_max), 0);
  EXPECT_EQ(bins.bin_for(std::numeric_limits<double>::infinity(), dt_max), 0);
  for (int k = 1; k <= 10; ++k) {
    const double exact = TimeBins::dt(k, dt_max);
    EXPECT_EQ(bins.bin_for(exact, dt_max), k) << "an exact power of two";
    EXPECT_EQ(bins.bin_for(std::nextafter(exact, 1.0), dt_max), k) << "just above";
    if (k < 10) EXPECT_EQ(bins.bin_for(std::nextafter(exact, 0.0), dt_max), k + 1) << "just below";
    // the step of the bin never exceeds the limit, and the next larger one would
    const double limit = exact * 1.37;
    const int b        = bins.bin_for(limit, dt_max);
    EXPECT_LE(TimeBins::dt(b, dt_max), limit);
    EXPECT_GT(TimeBins::dt(b - 1, dt_max), limit);
  }
  bool too_deep = false;
  EXPECT_EQ(bins.bin_for(TimeBins::dt(11, dt_max), dt_max, &too_deep), 10);
  EXPECT_TRUE(too_deep);
  for (double bad : {0.0, -1.0, std::nan("")}) {
    too_deep = false;
    EXPECT_EQ(bins.bin_for(bad, dt_max, &too_deep), 10);
    EXPECT_TRUE(too_deep) << bad;
  }
}

TEST(TimeBins, ActivityOverOneLargestStep)
{
  const int deepest  = 6;
  const IntTime fine = TimeBins::ticks(deepest);
  for (int k = 0; k <= deepest; ++k) {
    int active = 0;
    for (IntTime n = fine; n <= TimeBins::TICKS_PER_MAX; n += fine)
      active += TimeBins::is_active(n, k);
    EXPECT_EQ(active, 1 << k) << "bin " << k;
  }
}

TEST(TimeBins, SynchronisationRules)
{
  const TimeBins bins(12);
  EXPECT_EQ(bins.coarsest_synchronised(0), 0);
  EXPECT_EQ(bins.coarsest_synchronised(TimeBins::TICKS_PER_MAX), 0);
  EXPECT_EQ(bins.coarsest_synchronised(TimeBins::ticks(3)), 3);
  EXPECT_EQ(bins.coarsest_synchronised(3 * TimeBins::ticks(2)), 2);
  EXPECT_EQ(bins.coarsest_synchronised(5 * TimeBins::ticks(12)), 12);
  // a particle at the end of a bin-5 step, at an odd multiple of the bin-5 step: it
  // may go down to any bin at once, up only to bin 5
  const IntTime n = 7 * TimeBins::ticks(5);
  EXPECT_EQ(bins.next_bin(9, n), 9);
  EXPECT_EQ(bins.next_bin(5, n), 5);
  EXPECT_EQ(bins.next_bin(0, n), 5);
  EXPECT_EQ(bins.next_bin(20, n), 12) << "clamped to the deepest bin";
  // at a multiple of 4 bin-5 steps the bin-3 grid is synchronised too
  EXPECT_EQ(bins.next_bin(0, 8 * TimeBins::ticks(5)), 2);
}

TEST(TimeBins, LimiterAndWakeUp)
{
  EXPECT_EQ(TimeBins::limited_bin(1, 6, 2), 4);
  EXPECT_EQ(TimeBins::limited_bin(5, 6, 2), 5);
  // woken at tick n into bin 7: the first tick after n on the bin-7 grid
  const IntTime t7 = TimeBins::ticks(7);
  EXPECT_EQ(TimeBins::woken_step_end(3 * t7, 7), 4 * t7);
  EXPECT_EQ(TimeBins::woken_step_end(3 * t7 + 1, 7), 4 * t7);
  EXPECT_EQ(TimeBins::next_tick(3 * t7, 7), 4 * t7);
}

// Particles on a ring, each wanting a step from its own "signal velocity": a narrow
// region of small steps (a shock, 2^8 times smaller steps) moves around the ring. The
// driver applies the rules as the integrator will: active particles choose their bin
// from their limit, the limiter (levels 2: a factor 4) and the grid; inactive
// particles that the limiter would violate are woken up.
TEST(TimeBins, ScheduleWithAMovingShock)
{
  const int N = 64, levels = 2;
  const TimeBins bins(12);
  const double dt_max = 1.0;
  auto wanted         = [&](int i, double t) {
    const double shock = std::fmod(3.7 * t, double(N));    // position on the ring
    double d           = std::fabs(i - shock);
    d                  = std::min(d, N - d);
    return dt_max * (d < 1.5 ? 1.0 / 256.0 : 0.9);
  };
  std::vector<int> bin(N);
  std::vector<IntTime> end(N);
  for (int i = 0; i < N; ++i) bin[i] = bins.bin_for(wanted(i, 0.0), dt_max);
  auto neighbor_max = [&](int i) {
    int m = 0;
    for (int d = -2; d <= 2; ++d) m = std::max(m, bin[(i + d + N) % N]);
    return m;
  };
  for (int i = 0; i < N; ++i) bin[i] = TimeBins::limited_bin(bin[i], neighbor_max(i), levels);
  for (int i = 0; i < N; ++i) end[i] = TimeBins::ticks(bin[i]);

  IntTime n    = 0;
  long updates = 0, ticks_seen = 0;
  while (n < 20 * TimeBins::TICKS_PER_MAX) {
    int deepest = 0;
    for (int i = 0; i < N; ++i) deepest = std::max(deepest, bin[i]);
    n = TimeBins::next_tick(n, deepest);
    ++ticks_seen;
    const double t = TimeBins::time_of(n, dt_max);
    if (n % TimeBins::TICKS_PER_MAX == 0)
      for (int i = 0; i < N; ++i) ASSERT_EQ(end[i], n) << "every particle ends at a dt_max";
    // the active particles: their step ends now
    std::vector<int> active;
    for (int i = 0; i < N; ++i) {
      ASSERT_GE(end[i], n) << "a step was missed";
      if (end[i] == n) active.push_back(i);
    }
    for (int i : active) {
      const int own = bins.bin_for(wanted(i, t), dt_max);
      bin[i]        = bins.next_bin(own, n);
      ASSERT_LE(TimeBins::dt(bin[i], dt_max), wanted(i, t)) << "a step above the particle's limit";
    }
    // the limiter, for the active particles and by waking up the inactive ones
    for (int pass = 0; pass < levels + 2; ++pass)
      for (int i = 0; i < N; ++i) {
        const int need = TimeBins::limited_bin(bin[i], neighbor_max(i), levels);
        if (need == bin[i]) continue;
        const bool is_active = end[i] == n;
        bin[i]               = need;
        if (!is_active) {
          const IntTime woken = TimeBins::woken_step_end(n, need);
          ASSERT_LE(woken, end[i]) << "a wake-up may only shorten a step";
          end[i] = woken;
        }
      }
    for (int i : active) {
      end[i] = n + TimeBins::ticks(bin[i]);
      ++updates;
    }
    for (int i = 0; i < N; ++i) {
      ASSERT_EQ(end[i] % TimeBins::ticks(bin[i]), 0) << "a step that ends off its grid";
      ASSERT_GE(bin[i], neighbor_max(i) - levels) << "the limiter is violated";
    }
  }
  // the bins save work: far fewer updates than every particle on the smallest step
  const long global_updates = long(N) * 20 * 256;
  EXPECT_LT(updates, global_updates / 4) << updates << " updates in " << ticks_seen << " ticks";
  std::printf("%ld particle-updates in %ld ticks (every particle on the smallest step: %ld)\n",
              updates, ticks_seen, global_updates);
}
