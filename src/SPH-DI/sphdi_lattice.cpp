/* SPH-DI perfect-lattice check (see sphdi_lattice.h). */
#include "sphdi_lattice.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace SPHDI {

namespace {
  // a positive length or mean on a logarithmic grid of relative step LATTICE_TOLERANCE
  std::int64_t quantised(double v)
  {
    if (!(v > 0.0) || !std::isfinite(v)) return std::numeric_limits<std::int64_t>::min();
    return static_cast<std::int64_t>(std::llround(std::log(v) / LATTICE_TOLERANCE));
  }

  // splitmix64 finaliser: spreads nearby integers over all 64 bits
  std::uint64_t mix(std::uint64_t z)
  {
    z += 0x9e3779b97f4a7c15ULL;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
}    // namespace

std::uint64_t neighborhood_key(const double *r, int n, double support)
{
  double nearest = std::numeric_limits<double>::infinity(), sum_r2 = 0.0;
  std::int64_t inside = 0;
  for (int k = 0; k < n; k++) {
    nearest = std::min(nearest, r[k]);
    if (r[k] >= support) continue;
    inside++;
    sum_r2 += r[k] * r[k];
  }
  const double mean_r2 = inside > 0 ? sum_r2 / static_cast<double>(inside) : 0.0;
  std::uint64_t key    = mix(static_cast<std::uint64_t>(inside));
  key                  = mix(key ^ static_cast<std::uint64_t>(quantised(nearest)));
  return mix(key ^ static_cast<std::uint64_t>(quantised(mean_r2)));
}

void add_to_histogram(std::vector<long long> &histogram, std::uint64_t key)
{
  histogram.resize(LATTICE_BUCKETS, 0);
  histogram[key % LATTICE_BUCKETS]++;
}

std::vector<long long> neighborhood_histogram(const double *const *x, const double *h,
                                              const SupportNeighborList &list, int nlocal,
                                              double support_factor, const int *mask, int bit)
{
  std::vector<long long> histogram(LATTICE_BUCKETS, 0);
  std::vector<double> r;
  for (int i = 0; i < nlocal; i++) {
    if (mask && !(mask[i] & bit)) continue;
    const int *jlist = list.neighbors(i);
    const int jnum   = list.count(i);
    r.resize(jnum);
    for (int jj = 0; jj < jnum; jj++) {
      const int j     = jlist[jj];
      const double dx = x[i][0] - x[j][0], dy = x[i][1] - x[j][1], dz = x[i][2] - x[j][2];
      r[jj] = std::sqrt(dx * dx + dy * dy + dz * dz);
    }
    add_to_histogram(histogram, neighborhood_key(r.data(), jnum, support_factor * h[i]));
  }
  return histogram;
}

double lattice_fraction(const std::vector<long long> &histogram)
{
  long long total = 0;
  for (long long c : histogram) total += c;
  if (total == 0) return 0.0;
  const double large   = std::max(static_cast<double>(LATTICE_CLASS_MIN),
                                  LATTICE_CLASS_FRACTION * static_cast<double>(total));
  long long on_lattice = 0;
  for (long long c : histogram)
    if (static_cast<double>(c) >= large) on_lattice += c;
  return static_cast<double>(on_lattice) / static_cast<double>(total);
}

std::string lattice_warning(double fraction)
{
  char text[512];
  std::snprintf(text, sizeof(text),
                "Fix disph/h: %.0f%% of the particles sit on a perfect lattice (identical "
                "neighborhoods). The symmetric SPH forces keep a lattice perfect: its planes "
                "slide as rigid sheets and shocks and contacts come out wrong. Displace the atoms "
                "randomly by a few percent of the spacing (displace_atoms all random d d d seed) "
                "or start from a glass (see the package's doc/glass.md)",
                100.0 * fraction);
  return text;
}

}    // namespace SPHDI
