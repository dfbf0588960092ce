/* SPH-DI neighbor search for per-particle support radii.

   A pair (i, j) interacts when r_ij < max(H_i, H_j), H = 2h. One global cutoff
   from the largest H wastes work wherever h is small (at a 100:1 density contrast
   in 3-D the dense side would test ~100x more pairs than it uses), so the list is
   built here instead: particles are sorted into levels of similar radius
   (factors of 2^(1/3)), each level binned with cells of its own largest radius, and
   particle i searches every level with the radius that level can reach. Stored
   are the pairs with r < max(R_i, R_j) + skin, where R is the support at build
   time enlarged by a margin.

   The list is kept while it still holds every pair that interacts now (the
   Verlet-skin argument, with supports that change): a pair (i, j) it lacks had
   r_b >= max(R_i, R_j) + skin at the build, so now, with the displacements d_i,
   d_j since then, r >= max(R_i, R_j) + skin - |d_i| - |d_j|. It interacts when
   r < max(H_i, H_j), H = 2h the present support; say H_i is the larger. That
   needs |d_i| + |d_j| + H_i - R_i > skin, which cannot happen while
       H_k - R_k + |d_k| + D <= skin   for every atom k,   D = max_k |d_k|.
   Equivalently H_i <= complete_radius(i) = R_i + skin - |d_i| - D: every neighbor
   of i within that radius is in the list (the same bound, with j at its worst).
   The caller rebuilds when a support outgrows it; the list is then good for as
   long as the particles need to move skin/2 or the supports to use the margin.

   Threads: the owned atoms are split into contiguous chunks, a few per thread, each
   searched into a buffer of its own (the list is those buffers, not a copy of
   them); the pairs of each atom come in the order of the serial search, so the
   list is the same for any number of threads.

   The entries of atom i are split: first the j > i (the ghosts, whose indices follow
   the owned atoms, among them), then the owned j < i, each in the order of the
   search. A loop that takes each pair once (from its smaller index) reads the first
   part alone.

   Rows on demand (lazy): bin() bins the grids of all atoms at their positions and
   radii of now (an epoch) and searches no row; build_rows() searches the rows of the
   owned atoms asked for that have none in this epoch, from those grids and the
   positions of the epoch, so a row searched late is the row build() would have made
   at the epoch (the same entries in the same order), and the completeness argument
   above (displacements since the epoch) holds for it unchanged. A row of an earlier
   epoch is never read: bin() forgets every row (has_row). The grids stay for the
   epoch (a copy of the members' positions and radii: 64 bytes per owned atom on a
   3-D blast of 13500 on one rank); build() frees them. Rows built by several threads
   land in a buffer per thread, each row the same whatever the threads.
*/
#ifndef SPHDI_NEIGHBORS_H
#define SPHDI_NEIGHBORS_H

#include <cassert>
#include <cmath>
#include <cstddef>
#include <memory>
#include <vector>

namespace SPHDI {

class SupportNeighborList {
 public:
  // pairs of owned atoms [0, nlocal) with all atoms [0, nall) (owned and ghost);
  // with a mask, only atoms with (mask[j] & bit) take part (the others get no pairs):
  // every row searched, the grids freed after
  void build(const double *const *x, const double *radius, int nlocal, int nall, int dim,
             double skin, const int *mask = nullptr, int bit = 0, int nthreads = 1);
  // the same epoch as build, but no row searched: the grids are kept for build_rows
  // (an owned atom outside the mask has its empty row at once)
  void bin(const double *const *x, const double *radius, int nlocal, int nall, int dim, double skin,
           const int *mask = nullptr, int bit = 0, int nthreads = 1);
  // after bin: the rows of atoms[0 .. n) (owned) that have none in this epoch, each
  // the row build() would have made at the epoch
  void build_rows(const int *atoms, int n, int nthreads = 1);
  // whether owned atom i has its row in this epoch (every row after build)
  bool has_row(int i) const { return row_buffer_[i] >= 0; }
  // rows searched in this epoch (the atoms of the mask), and their entries
  long long rows() const { return rows_; }
  long long size() const { return entries_; }

  int count(int i) const
  {
    assert(has_row(i));
    return count_[i];
  }
  // the first forward_count(i) entries of neighbors(i) are the j > i (in the order of
  // the search), the others the owned j < i: a loop over each pair once reads those alone
  int forward_count(int i) const
  {
    assert(has_row(i));
    return forward_[i];
  }
  const int *neighbors(int i) const
  {
    assert(has_row(i));
    return buffers_[row_buffer_[i]].pairs.data.get() + row_begin_[i];
  }
  // |x_i - x_i at the build| of owned atom i
  double displacement(int i, const double *const *x) const
  {
    const double *b = &built_x_[3 * i];
    const double dx = x[i][0] - b[0], dy = x[i][1] - b[1], dz = x[i][2] - b[2];
    return std::sqrt(dx * dx + dy * dy + dz * dz);
  }
  // the radius within which every neighbor of owned atom i is in the list, given its
  // displacement since the build and the largest one of any atom, max_displacement
  double complete_radius(int i, double displacement_i, double max_displacement) const
  {
    return radius_[i] + skin_ - displacement_i - max_displacement;
  }
  // radius each owned atom had when the list was built, and the skin
  double built_radius(int i) const { return radius_[i]; }
  double skin() const { return skin_; }
  // bytes held: rows, grids (kept between bin and the next epoch), per-atom arrays
  double memory_bytes() const;

 private:
  // atoms of one level binned in cells, with a contiguous copy of what the search reads.
  // A search scans rows of cells along x (contiguous in the member arrays), so cells
  // are X_CELLS_PER_SIZE times thinner in x than in y and z: a row then ends close to
  // the sphere at no extra cost per row
  struct Grid {
    static constexpr int X_CELLS_PER_SIZE = 6;
    int ncell[3]                          = {1, 1, 1};
    double cell[3]                        = {1.0, 1.0, 1.0};
    double inv_cell[3]                    = {1.0, 1.0, 1.0};
    std::vector<int> start;    // CSR offsets of the cells into members
    std::vector<int> members;
    std::vector<double> px, py, pz,
        preach;    // members' positions and radius + skin, in cell order
    // counts_only: the cell offsets alone (for occupied(); no members, no copies)
    void bin(const double *const *x, const double *radius, const std::vector<int> &atoms,
             const double lo[3], const double hi[3], int dim, double size, double skin,
             bool counts_only);
    bool occupied(const double lo[3], double xi, double yi, double zi, double reach) const;
    void release();
  };
  // particles of similar radius: a fine grid (cells of FINE_CELL the level's reach) for
  // searches from particles of this size or larger, a coarse one (cells of the full
  // reach) for searches from smaller particles, which see few members per cell (built
  // only where a particle that small exists), and blocks of the largest reach of all
  // (cell counts only) to find cheaply that none of the level is near
  struct Level {
    double rmax  = 0.0;
    double lo[3] = {0.0, 0.0, 0.0}, hi[3] = {0.0, 0.0, 0.0};    // members' bounding box
    std::vector<int> atoms;                                     // (until its grids are binned)
    int natoms = 0;
    Grid fine, coarse, blocks;
  };
  static constexpr int LEVELS_PER_OCTAVE = 3;
  // the cells of a fine grid, in y and z, in units of the level's reach: a search
  // then scans ~11 rows of cells holding ~2.7 times the members of its sphere (at 1/2:
  // ~21 rows, 2.0 times); the set-up of a row costs more than the extra distance tests
  static constexpr double FINE_CELL = 0.8;
  static constexpr int MAXLEVEL     = 33;    // radii over 2^11 = 2048 apart share the last level
  // a level searched from particle i through its coarse grid: rmax > COARSE_RATIO R_i
  static constexpr double COARSE_RATIO = 1.5;
  // a buffer of ints that grows by doubling and is never initialised: the pages of
  // its spare capacity are not touched, so they cost no resident memory
  struct PairBuffer {
    std::unique_ptr<int[]> data;
    size_t capacity = 0;
    void ensure(size_t used, size_t need);    // keeping the first `used` entries
  };
  // rows of owned atoms, one after the other: a chunk's (build) or a thread's (build_rows);
  // a new epoch reuses the buffer
  struct RowBuffer {
    PairBuffer pairs;
    int used = 0;
    std::vector<int> backward;    // scratch of the split of one atom's entries
  };
  std::vector<RowBuffer> buffers_;
  // chunks per thread: the threads take them one at a time (a thread that gets less
  // of a core, on a busy machine, takes fewer)
  static constexpr int CHUNKS_PER_THREAD = 8;
  // the row of owned atom i: buffers_[row_buffer_[i]] from row_begin_[i] (-1: none yet
  // in this epoch), count_[i] entries, the first forward_[i] of them j > i
  std::vector<int> row_buffer_, row_begin_, count_, forward_;
  long long rows_ = 0, entries_ = 0;
  std::vector<double> radius_;
  std::vector<double> built_x_;    // positions of the owned atoms at the build
  std::vector<int> level_of_;      // level of each owned atom (-1: outside the mask)
  double skin_ = 0.0;
  Level levels_[MAXLEVEL];
  int nlevel_   = 0;
  double lo_[3] = {0.0, 0.0, 0.0};
  bool binned_  = false;    // the grids of this epoch exist (bin, until the next epoch)
  void start_epoch(const double *const *x, const double *radius, int nlocal, int nall, int dim,
                   double skin, const int *mask, int bit, int nthreads);
  void release_grids();
  void search_row(int i, RowBuffer &out);
  int search(const Grid &g, int self, double xi, double yi, double zi, double ri_reach,
             double reach, PairBuffer &out, int n) const;
};

}    // namespace SPHDI

#endif
