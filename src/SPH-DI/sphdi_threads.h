/* SPH-DI threads: the few OpenMP helpers the threaded loops share.

   The thread count is the caller's (LAMMPS' comm->nthreads, set by `package omp N`
   or OMP_NUM_THREADS); a build without OpenMP runs every loop on one thread.
   Work is split into contiguous chunks of consecutive items, chunk c always to
   the same thread for a given count (a static schedule), so that a run repeats
   itself to the bit and the sums of each item keep the order of the serial loop. */
#ifndef SPHDI_THREADS_H
#define SPHDI_THREADS_H

#if defined(_OPENMP)
#  include <omp.h>
#endif

namespace SPHDI {

inline int thread_index()
{
#if defined(_OPENMP)
  return omp_get_thread_num();
#else
  return 0;
#endif
}

inline int threads_running()
{
#if defined(_OPENMP)
  return omp_get_num_threads();
#else
  return 1;
#endif
}

// whether this build threads its loops at all
constexpr bool threads_available()
{
#if defined(_OPENMP)
  return true;
#else
  return false;
#endif
}

// [begin, end) of chunk c when n items are split into nchunk contiguous chunks
inline void chunk_range(int n, int nchunk, int c, int &begin, int &end)
{
  const long long nn = n;
  begin              = static_cast<int>(nn * c / nchunk);
  end                = static_cast<int>(nn * (c + 1) / nchunk);
}

}    // namespace SPHDI

#endif
