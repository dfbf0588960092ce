/* SPH-DI: the arithmetic of individual, power-of-two time steps (no LAMMPS inside).

   A particle in bin k takes the step dt_k = dt_max / 2^k, k = 0 .. max_bin. Time is
   counted on an integer timeline of TICKS_PER_MAX = 2^MAX_BIN ticks per dt_max, so a
   bin-k step is 2^(MAX_BIN - k) ticks and every comparison of times is exact (no
   floating-point drift between the bins, the scheme of GADGET and SWIFT). The rules:

   - a particle is active at tick n when its step ends there: n is a multiple of its
     step (all steps start at a multiple of their own length);
   - when it is active it may take a smaller step (a larger k) at once, and a larger
     step only as large as the steps synchronised at n: the smallest k' whose step
     divides n (a step must begin on its own grid);
   - the limiter of Saitoh & Makino (2009): no particle's step is more than 2^levels
     times that of any neighbor, k_i >= max_j k_j - levels;
   - a wake-up: a particle that is mid-step when a neighbor needs it to be at k'
     (a shock arrives) ends its step at the first tick after n on the k' grid,
     instead of waiting for the end of its own long step.

   Physical times are t = t0 + n dt_max / 2^MAX_BIN, exact in binary floating point. */
#ifndef SPHDI_TIMEBINS_H
#define SPHDI_TIMEBINS_H

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace SPHDI {

using IntTime = std::int64_t;

class TimeBins {
 public:
  // the deepest bin any run may use: steps down to dt_max / 2^MAX_BIN, and 2^(62 -
  // MAX_BIN) = 4e9 steps of dt_max before the integer timeline overflows
  static constexpr int MAX_BIN           = 30;
  static constexpr IntTime TICKS_PER_MAX = IntTime(1) << MAX_BIN;

  // max_bin = the deepest bin of this run (clamped to 0 .. MAX_BIN)
  explicit TimeBins(int max_bin = MAX_BIN) : max_bin_(std::clamp(max_bin, 0, MAX_BIN)) {}

  int max_bin() const { return max_bin_; }

  // the length of a bin's step in ticks and in time
  static IntTime ticks(int bin) { return IntTime(1) << (MAX_BIN - bin); }
  static double dt(int bin, double dt_max) { return std::ldexp(dt_max, -bin); }
  static double time_of(IntTime n, double dt_max) { return std::ldexp(dt_max, -MAX_BIN) * n; }

  // the bin of the largest power-of-two fraction of dt_max that does not exceed
  // dt_wanted (bin 0 for dt_wanted >= dt_max, +inf included); a particle that needs a
  // smaller step than the deepest bin (or whose dt_wanted is <= 0 or NaN) gets
  // max_bin and `too_deep` is set
  int bin_for(double dt_wanted, double dt_max, bool *too_deep = nullptr) const
  {
    if (too_deep) *too_deep = false;
    if (dt_wanted >= dt_max) return 0;
    if (!(dt_wanted > 0.0)) {
      if (too_deep) *too_deep = true;
      return max_bin_;
    }
    // dt_max / 2^k <= dt_wanted  <=>  k >= log2(dt_max / dt_wanted)
    int k = static_cast<int>(std::ceil(std::log2(dt_max / dt_wanted)));
    // ceil(log2) may land one off by rounding: settle on the exact comparison
    while (k > 0 && dt(k - 1, dt_max) <= dt_wanted) --k;
    while (k <= max_bin_ && dt(k, dt_max) > dt_wanted) ++k;
    if (k > max_bin_) {
      if (too_deep) *too_deep = true;
      return max_bin_;
    }
    return k;
  }

  // is a particle of this bin active (at the end of its step) at tick n
  static bool is_active(IntTime n, int bin) { return n % ticks(bin) == 0; }

  // the smallest bin synchronised at tick n: the largest step that may begin there
  int coarsest_synchronised(IntTime n) const
  {
    int k = 0;
    while (k < max_bin_ && n % ticks(k) != 0) ++k;
    return k;
  }

  // the bin an active particle at tick n takes next when its own limits want `wanted`
  // (smaller steps at once, larger ones only as far as the grid at n allows)
  int next_bin(int wanted, IntTime n) const
  {
    return std::clamp(std::max(wanted, coarsest_synchronised(n)), 0, max_bin_);
  }

  // the limiter: the bin a particle may keep next to a neighbor in max_neighbor_bin
  static int limited_bin(int own, int max_neighbor_bin, int levels)
  {
    return std::max(own, max_neighbor_bin - levels);
  }

  // the end of the step of a particle woken at tick n into bin new_bin: the first
  // tick after n on that bin's grid
  static IntTime woken_step_end(IntTime n, int new_bin)
  {
    const IntTime t = ticks(new_bin);
    return (n / t + 1) * t;
  }

  // the tick the system moves to from n when the deepest occupied bin is `deepest`:
  // the next end of a step of any particle
  static IntTime next_tick(IntTime n, int deepest)
  {
    return (n / ticks(deepest) + 1) * ticks(deepest);
  }

 private:
  int max_bin_;
};

}    // namespace SPHDI

#endif
