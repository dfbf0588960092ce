/* SPH-DI perfect-lattice check.

   SPH forces between identical neighborhoods are exactly symmetric, so particles
   started on a perfect lattice stay on it: its planes slide past each other as
   rigid sheets instead of flowing, and shocks and contacts come out wrong (a 3-D
   Sod tube of two simple cubic lattices leaves the dense star region ~25% too
   dense). A few percent of random displacement, or a glass, removes this.

   The check describes each particle's neighborhood by three numbers that are
   equal, to round-off, for particles of the same lattice site and differ between
   particles of a glass or a jittered lattice: the number of other particles
   within its support, the distance to its nearest neighbor, and the mean squared
   distance to those inside the support. These are quantised to a relative
   LATTICE_TOLERANCE and hashed into a histogram of LATTICE_BUCKETS bins, which
   ranks sum element-wise (one reduction of a fixed size). A bin holding more than
   LATTICE_CLASS_FRACTION of all particles (and at least LATTICE_CLASS_MIN) is one
   lattice site repeated; the particles in such bins are "on a lattice". Replicas
   of a periodic glass tile also repeat, but each only as often as there are tiles,
   far below the class fraction.
*/
#ifndef SPHDI_LATTICE_H
#define SPHDI_LATTICE_H

#include "sphdi_neighbors.h"

#include <cstdint>
#include <string>
#include <vector>

namespace SPHDI {

constexpr int LATTICE_BUCKETS           = 16384;
constexpr double LATTICE_TOLERANCE      = 1.0e-6;    // relative: neighborhoods equal to 1 in 10^6
constexpr double LATTICE_CLASS_FRACTION = 0.01;
constexpr long long LATTICE_CLASS_MIN   = 8;
constexpr double LATTICE_WARN_FRACTION  = 0.1;    // warn when this fraction is on a lattice

// the hashed description of one neighborhood: distances r[0..n) to other
// particles (any order; those at r >= support are ignored except for the nearest)
std::uint64_t neighborhood_key(const double *r, int n, double support);

// the histogram of this rank's particles [0, nlocal) over the keys of their
// neighborhoods within support_factor * h_i (candidates from the support list);
// element-wise sums of the ranks' histograms give the global one. With a mask,
// only the particles with (mask[i] & bit) are counted (those the list was built for)
std::vector<long long> neighborhood_histogram(const double *const *x, const double *h,
                                              const SupportNeighborList &list, int nlocal,
                                              double support_factor, const int *mask = nullptr,
                                              int bit = 0);
void add_to_histogram(std::vector<long long> &histogram, std::uint64_t key);

// the fraction of all particles in repeated lattice sites, from the global histogram
double lattice_fraction(const std::vector<long long> &histogram);

// the warning fix disph/h prints when the fraction reaches LATTICE_WARN_FRACTION
std::string lattice_warning(double fraction);

}    // namespace SPHDI

#endif
