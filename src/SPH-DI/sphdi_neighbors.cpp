/* SPH-DI neighbor search for per-particle support radii (see sphdi_neighbors.h). */
#include "sphdi_neighbors.h"

#include "sphdi_threads.h"

#include <algorithm>
#include <cmath>

namespace SPHDI {

namespace {
  // index of the cell holding coordinate p (cells of width 1 / inv_cell from lo), clamped
  // to [0, ncell - 1]; the clamp comes first, so the cast is a floor
  int clamped_cell(double p, double lo, double inv_cell, int ncell)
  {
    return static_cast<int>(
        std::min(static_cast<double>(ncell - 1), std::max(0.0, (p - lo) * inv_cell)));
  }
}    // namespace

/* bin `atoms` with cells no smaller than `size` in y and z (size / X_CELLS_PER_SIZE in
   x), and not many more cells than atoms (a sparse level of small particles would
   otherwise get a huge grid) */
void SupportNeighborList::Grid::bin(const double *const *x, const double *radius,
                                    const std::vector<int> &atoms, const double lo[3],
                                    const double hi[3], int dim, double size, double skin,
                                    bool counts_only)
{
  const long long cap = 8LL * X_CELLS_PER_SIZE * static_cast<long long>(atoms.size()) + 64;
  for (;;) {
    long long total = 1;
    for (int d = 0; d < 3; d++) {
      const double extent = hi[d] - lo[d];
      const double width  = d == 0 ? size / X_CELLS_PER_SIZE : size;
      ncell[d]            = (d < dim) ? std::max(1, static_cast<int>(extent / width)) : 1;
      cell[d]             = ncell[d] > 1 ? extent / ncell[d] : std::max(extent, width);
      inv_cell[d]         = 1.0 / cell[d];
      total *= ncell[d];
    }
    if (total <= cap) break;
    size *= 1.26;
  }
  const int ncells = ncell[0] * ncell[1] * ncell[2];
  const int n      = static_cast<int>(atoms.size());
  std::vector<int> cell_of(n);
  start.assign(ncells + 1, 0);
  for (int m = 0; m < n; m++) {
    const int j = atoms[m];
    int c[3];
    for (int d = 0; d < 3; d++)
      c[d] = std::min(ncell[d] - 1, static_cast<int>((x[j][d] - lo[d]) * inv_cell[d]));
    cell_of[m] = (c[2] * ncell[1] + c[1]) * ncell[0] + c[0];
    start[cell_of[m] + 1]++;
  }
  for (int c = 0; c < ncells; c++) start[c + 1] += start[c];
  if (counts_only) {
    members.clear();
    px.clear();
    py.clear();
    pz.clear();
    preach.clear();
    return;
  }
  members.resize(n);
  std::vector<int> fill(start.begin(), start.end() - 1);
  for (int m = 0; m < n; m++) members[fill[cell_of[m]]++] = atoms[m];
  px.resize(n);
  py.resize(n);
  pz.resize(n);
  preach.resize(n);
  for (int m = 0; m < n; m++) {
    const int j = members[m];
    px[m]       = x[j][0];
    py[m]       = x[j][1];
    pz[m]       = x[j][2];
    preach[m]   = radius[j] + skin;
  }
}

void SupportNeighborList::Grid::release()
{
  for (auto *v : {&start, &members}) std::vector<int>().swap(*v);
  for (auto *v : {&px, &py, &pz, &preach}) std::vector<double>().swap(*v);
}

/* whether any member lies in the cells of the cube of half-width reach around p */
bool SupportNeighborList::Grid::occupied(const double lo[3], double xi, double yi, double zi,
                                         double reach) const
{
  const int xlo = clamped_cell(xi - reach, lo[0], inv_cell[0], ncell[0]);
  const int xhi = clamped_cell(xi + reach, lo[0], inv_cell[0], ncell[0]);
  const int ylo = clamped_cell(yi - reach, lo[1], inv_cell[1], ncell[1]);
  const int yhi = clamped_cell(yi + reach, lo[1], inv_cell[1], ncell[1]);
  const int zlo = clamped_cell(zi - reach, lo[2], inv_cell[2], ncell[2]);
  const int zhi = clamped_cell(zi + reach, lo[2], inv_cell[2], ncell[2]);
  for (int cz = zlo; cz <= zhi; cz++)
    for (int cy = ylo; cy <= yhi; cy++) {
      const int row = (cz * ncell[1] + cy) * ncell[0];
      if (start[row + xhi + 1] > start[row + xlo]) return true;
    }
  return false;
}

/* append to out from position n the members of grid g other than `self` within
   max(ri_reach, R_j + skin) of (xi, yi, zi) (ri_reach = R_i + skin, reach the largest
   such distance in the grid); returns the new end. Only the rows of cells that the
   sphere of radius reach touches are scanned, each over the x range the sphere
   has there. The test appends every candidate and advances the end only for a
   pair: no branch to mispredict on the ~50% that fail. out grows when a row could
   overflow it (a row appends at most its members) */
int SupportNeighborList::search(const Grid &g, int self, double xi, double yi, double zi,
                                double ri_reach, double reach, PairBuffer &out, int n) const
{
  const double *px = g.px.data(), *py = g.py.data(), *pz = g.pz.data();
  const double *preach = g.preach.data();
  const int *members = g.members.data(), *start = g.start.data();
  const int nx = g.ncell[0], ny = g.ncell[1];
  const double cy_width = g.cell[1], cz_width = g.cell[2], inv_cx = g.inv_cell[0];
  const double reach_sq = reach * reach;
  const int zlo         = clamped_cell(zi - reach, lo_[2], g.inv_cell[2], g.ncell[2]);
  const int zhi         = clamped_cell(zi + reach, lo_[2], g.inv_cell[2], g.ncell[2]);
  const int ylo         = clamped_cell(yi - reach, lo_[1], g.inv_cell[1], ny);
  const int yhi         = clamped_cell(yi + reach, lo_[1], g.inv_cell[1], ny);
  for (int cz = zlo; cz <= zhi; cz++) {
    const double z0 = lo_[2] + cz * cz_width;
    const double dz = std::max(0.0, std::max(z0 - zi, zi - (z0 + cz_width)));
    for (int cy = ylo; cy <= yhi; cy++) {
      const double y0 = lo_[1] + cy * cy_width;
      const double dy = std::max(0.0, std::max(y0 - yi, yi - (y0 + cy_width)));
      const double d2 = dy * dy + dz * dz;
      if (d2 >= reach_sq) continue;
      const double halfwidth = std::sqrt(reach_sq - d2);
      const int row          = (cz * ny + cy) * nx;
      // the cells of one row are contiguous in the member arrays
      const int mbegin = start[row + clamped_cell(xi - halfwidth, lo_[0], inv_cx, nx)];
      const int mend   = start[row + clamped_cell(xi + halfwidth, lo_[0], inv_cx, nx) + 1];
      // (the test inline: a call on every row would spill the registers of the loop)
      const size_t need = static_cast<size_t>(n) + (mend - mbegin);
      if (need > out.capacity) out.ensure(n, need);
      int *o = out.data.get();
      for (int m = mbegin; m < mend; m++) {
        const double dx = xi - px[m], dy = yi - py[m], dz = zi - pz[m];
        const double cut = std::max(ri_reach, preach[m]);
        o[n]             = members[m];
        n += (dx * dx + dy * dy + dz * dz < cut * cut) & (members[m] != self);
      }
    }
  }
  return n;
}

void SupportNeighborList::PairBuffer::ensure(size_t used, size_t need)
{
  if (need <= capacity) return;
  const size_t grown = std::max(need, 2 * capacity + 1024);
  std::unique_ptr<int[]> larger(new int[grown]);
  std::copy(data.get(), data.get() + used, larger.get());
  data     = std::move(larger);
  capacity = grown;
}

/* the row of owned atom i (of the mask) at the end of `out`, from the grids of the
   epoch and i's position and radius there */
void SupportNeighborList::search_row(int i, RowBuffer &out)
{
  int n            = out.used;
  const double ri  = radius_[i];
  const double *xb = &built_x_[3 * i];
  const double xi = xb[0], yi = xb[1], zi = xb[2];
  const Level &own = levels_[level_of_[i]];
  const int n0     = n;
  for (int l = 0; l < nlevel_; l++) {
    const Level &lev = levels_[l];
    if (lev.natoms == 0) continue;
    const double reach = std::max(ri, lev.rmax) + skin_;
    // skip a level none of whose members can be within reach
    if (xi + reach < lev.lo[0] || xi - reach > lev.hi[0] || yi + reach < lev.lo[1] ||
        yi - reach > lev.hi[1] || zi + reach < lev.lo[2] || zi - reach > lev.hi[2])
      continue;
    if (&lev != &own && !lev.blocks.occupied(lo_, xi, yi, zi, reach)) continue;
    n = search((lev.rmax > COARSE_RATIO * ri) ? lev.coarse : lev.fine, i, xi, yi, zi, ri + skin_,
               reach, out.pairs, n);
  }
  // the entries j > i first, then the j < i, each in search order (every entry is
  // written to both places, the ends advanced by the test: no branch)
  int *p = out.pairs.data.get();
  if (out.backward.size() < static_cast<size_t>(n - n0)) out.backward.resize(n - n0);
  int *back = out.backward.data();
  int nf = n0, nb = 0;
  for (int k = n0; k < n; k++) {
    const int j = p[k];
    p[nf]       = j;
    back[nb]    = j;
    nf += j > i;
    nb += j < i;
  }
  std::copy(back, back + nb, p + nf);
  row_buffer_[i] = static_cast<int>(&out - buffers_.data());
  row_begin_[i]  = n0;
  count_[i]      = n - n0;
  forward_[i]    = nf - n0;
  out.used       = n;
}

/* the common part of build and bin: the positions and radii of the epoch, the rows
   forgotten (those outside the mask empty), the levels and their grids binned */
void SupportNeighborList::start_epoch(const double *const *x, const double *radius, int nlocal,
                                      int nall, int dim, double skin, const int *mask, int bit,
                                      int nthreads)
{
  radius_.assign(radius, radius + nlocal);
  skin_ = skin;
  built_x_.resize(3 * static_cast<size_t>(nlocal));
  for (int i = 0; i < nlocal; i++)
    for (int d = 0; d < 3; d++) built_x_[3 * i + d] = x[i][d];
  auto in_group = [mask, bit](int j) {
    return !mask || (mask[j] & bit);
  };
  // no row yet; an owned atom outside the mask has its (empty) row in buffer 0
  if (buffers_.empty()) buffers_.resize(1);
  for (RowBuffer &b : buffers_) b.used = 0;
  row_buffer_.assign(nlocal, -1);
  row_begin_.assign(nlocal, 0);
  count_.assign(nlocal, 0);
  forward_.assign(nlocal, 0);
  level_of_.assign(nlocal, -1);
  for (int i = 0; i < nlocal; i++)
    if (!in_group(i)) row_buffer_[i] = 0;
  rows_ = entries_ = 0;
  binned_          = false;
  nthreads         = std::max(1, nthreads);
  // a pair is stored within max(R_i, R_j) + skin <= (largest radius) + skin: a ghost
  // farther than that from the box of the owned members along an axis has no pair and
  // is not binned (the ghost cutoff, from the largest h the run allows, is wider)
  double olo[3] = {INFINITY, INFINITY, INFINITY}, ohi[3] = {-INFINITY, -INFINITY, -INFINITY};
  double rall = 0.0;
  for (int j = 0; j < nall; j++) {
    if (!in_group(j)) continue;
    rall = std::max(rall, radius[j]);
    if (j >= nlocal) continue;
    for (int d = 0; d < 3; d++) {
      olo[d] = std::min(olo[d], x[j][d]);
      ohi[d] = std::max(ohi[d], x[j][d]);
    }
  }
  const double pad = rall + skin;
  auto member      = [&](int j) {
    if (!in_group(j)) return false;
    if (j < nlocal) return true;
    for (int d = 0; d < 3; d++)
      if (x[j][d] < olo[d] - pad || x[j][d] > ohi[d] + pad) return false;
    return true;
  };
  nlevel_ = 0;
  for (auto &lev : levels_) {
    lev.rmax   = 0.0;
    lev.natoms = 0;
    lev.atoms.clear();
  }
  // the members (ascending), their bounding box, largest radius, smallest owned radius
  std::vector<int> members;
  members.reserve(nall);
  double hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (int d = 0; d < 3; d++) lo_[d] = INFINITY;
  double rmax = 0.0, rmin_owned = INFINITY;
  for (int j = 0; j < nall; j++) {
    if (!member(j)) continue;
    members.push_back(j);
    for (int d = 0; d < 3; d++) {
      lo_[d] = std::min(lo_[d], x[j][d]);
      hi[d]  = std::max(hi[d], x[j][d]);
    }
    rmax = std::max(rmax, radius[j]);
    if (j < nlocal) rmin_owned = std::min(rmin_owned, radius[j]);
  }
  if (members.empty()) return;

  // levels: radius in (top 2^-((l+1)/k), top 2^-(l/k)], k levels per octave, with
  // top = rmax 2^(1/2k): radii a power of 2^(1/k) below rmax (the h of density
  // ratios that are powers of two, as in most test set-ups) sit at the centre of a
  // level, not on a boundary that would split one population over two levels.
  // Counted first, so that each level's list is allocated once
  const double top = rmax * std::exp2(0.5 / LEVELS_PER_OCTAVE);
  std::vector<unsigned char> level_of_member(members.size());
  int count[MAXLEVEL] = {0};
  for (size_t k = 0; k < members.size(); k++) {
    const int j = members[k];
    int l       = MAXLEVEL - 1;
    if (radius[j] > 0.0)
      l = std::min(MAXLEVEL - 1, static_cast<int>(LEVELS_PER_OCTAVE * std::log2(top / radius[j])));
    l                  = std::max(l, 0);
    level_of_member[k] = static_cast<unsigned char>(l);
    count[l]++;
  }
  for (int l = 0; l < MAXLEVEL; l++) levels_[l].atoms.reserve(count[l]);
  for (size_t k = 0; k < members.size(); k++) {
    const int j = members[k];
    const int l = level_of_member[k];
    if (j < nlocal) level_of_[j] = l;
    Level &lev = levels_[l];
    if (lev.atoms.empty())
      for (int d = 0; d < 3; d++) lev.lo[d] = lev.hi[d] = x[j][d];
    lev.atoms.push_back(j);
    lev.rmax = std::max(lev.rmax, radius[j]);
    for (int d = 0; d < 3; d++) {
      lev.lo[d] = std::min(lev.lo[d], x[j][d]);
      lev.hi[d] = std::max(lev.hi[d], x[j][d]);
    }
    nlevel_ = std::max(nlevel_, l + 1);
  }
  // the grids of every level, each binned by one thread: fine cells of FINE_CELL the
  // level's reach (in y and z), coarse cells of the full reach where a particle
  // searches it with a radius below rmax / COARSE_RATIO, blocks of the largest reach
  const int njobs = 3 * nlevel_;
#if defined(_OPENMP)
#  pragma omp parallel for schedule(dynamic, 1) num_threads(nthreads) if (nthreads > 1)
#endif
  for (int job = 0; job < njobs; job++) {
    Level &lev    = levels_[job / 3];
    Grid *grid[3] = {&lev.fine, &lev.coarse, &lev.blocks};
    Grid &g       = *grid[job % 3];
    if (lev.atoms.empty() || (&g == &lev.coarse && !(lev.rmax > COARSE_RATIO * rmin_owned))) {
      g.release();
      continue;
    }
    const double size = &g == &lev.fine     ? FINE_CELL * (lev.rmax + skin)
                        : &g == &lev.coarse ? lev.rmax + skin
                                            : rmax + skin;
    g.bin(x, radius, lev.atoms, lo_, hi, dim, size, skin, &g == &lev.blocks);
  }
  // the grids hold what the search reads: the members' list is not kept (nor the
  // grids of levels an earlier epoch had)
  for (int l = nlevel_; l < MAXLEVEL; l++)
    for (Grid *g : {&levels_[l].fine, &levels_[l].coarse, &levels_[l].blocks}) g->release();
  for (int l = 0; l < nlevel_; l++) {
    Level &lev = levels_[l];
    lev.natoms = static_cast<int>(lev.atoms.size());
    std::vector<int>().swap(lev.atoms);
  }
  binned_ = true;
}

void SupportNeighborList::release_grids()
{
  for (int l = 0; l < nlevel_; l++) {
    Level &lev = levels_[l];
    for (Grid *g : {&lev.fine, &lev.coarse, &lev.blocks}) g->release();
  }
  std::vector<int>().swap(level_of_);
  binned_ = false;
}

void SupportNeighborList::build(const double *const *x, const double *radius, int nlocal, int nall,
                                int dim, double skin, const int *mask, int bit, int nthreads)
{
  // chunks of equal numbers of owned atoms, CHUNKS_PER_THREAD per thread, each into
  // its own buffer
  nthreads = std::max(1, nthreads);
  const int chunk_atoms =
      std::max(1, nthreads == 1 ? nlocal : nlocal / (CHUNKS_PER_THREAD * nthreads) + 1);
  const int nchunk = std::max(1, (nlocal + chunk_atoms - 1) / chunk_atoms);
  buffers_.resize(nchunk);
  start_epoch(x, radius, nlocal, nall, dim, skin, mask, bit, nthreads);
  if (!binned_) return;
  // search: i meets level l within max(R_i, rmax_l) + skin, the chunks taken by the
  // threads one at a time
#if defined(_OPENMP)
#  pragma omp parallel for schedule(dynamic, 1) num_threads(nthreads) if (nchunk > 1)
#endif
  for (int c = 0; c < nchunk; c++) {
    const int last = std::min(nlocal, (c + 1) * chunk_atoms);
    for (int i = c * chunk_atoms; i < last; i++)
      if (level_of_[i] >= 0) search_row(i, buffers_[c]);
  }
  for (int i = 0; i < nlocal; i++)
    if (level_of_[i] >= 0) {
      rows_++;
      entries_ += count_[i];
    }
  // the grids serve the search only: their memory (a copy of the positions and radii
  // of all owned and ghost atoms) is returned until the next build
  release_grids();
}

void SupportNeighborList::bin(const double *const *x, const double *radius, int nlocal, int nall,
                              int dim, double skin, const int *mask, int bit, int nthreads)
{
  nthreads = std::max(1, nthreads);
  if (static_cast<int>(buffers_.size()) < nthreads) buffers_.resize(nthreads);
  start_epoch(x, radius, nlocal, nall, dim, skin, mask, bit, nthreads);
}

void SupportNeighborList::build_rows(const int *atoms, int n, int nthreads)
{
  std::vector<int> pending;
  for (int k = 0; k < n; k++)
    if (!has_row(atoms[k])) pending.push_back(atoms[k]);
  if (pending.empty()) return;
  assert(binned_);
  const int npending = static_cast<int>(pending.size());
  nthreads           = std::max(1, std::min(nthreads, static_cast<int>(buffers_.size())));
  // chunks of the pending atoms, CHUNKS_PER_THREAD per thread; a thread appends the
  // rows of the chunks it takes to its own buffer
  const int chunk_atoms = nthreads == 1 ? npending : npending / (CHUNKS_PER_THREAD * nthreads) + 1;
  const int nchunk      = (npending + chunk_atoms - 1) / chunk_atoms;
#if defined(_OPENMP)
#  pragma omp parallel for schedule(dynamic, 1) num_threads(nthreads) if (nchunk > 1)
#endif
  for (int c = 0; c < nchunk; c++) {
    RowBuffer &out = buffers_[SPHDI::thread_index()];
    const int last = std::min(npending, (c + 1) * chunk_atoms);
    for (int k = c * chunk_atoms; k < last; k++) search_row(pending[k], out);
  }
  rows_ += npending;
  for (int i : pending) entries_ += count_[i];
}

double SupportNeighborList::memory_bytes() const
{
  double bytes = 0.0;
  for (const RowBuffer &b : buffers_)
    bytes += static_cast<double>(b.pairs.capacity + b.backward.capacity()) * sizeof(int);
  for (const auto *v : {&row_buffer_, &row_begin_, &count_, &forward_, &level_of_})
    bytes += static_cast<double>(v->capacity()) * sizeof(int);
  bytes += static_cast<double>(radius_.capacity() + built_x_.capacity()) * sizeof(double);
  for (int l = 0; l < MAXLEVEL; l++)
    for (const Grid *g : {&levels_[l].fine, &levels_[l].coarse, &levels_[l].blocks})
      bytes += static_cast<double>(g->start.capacity() + g->members.capacity()) * sizeof(int) +
               static_cast<double>(g->px.capacity() + g->py.capacity() + g->pz.capacity() +
                                   g->preach.capacity()) *
                   sizeof(double);
  return bytes;
}

}    // namespace SPHDI
