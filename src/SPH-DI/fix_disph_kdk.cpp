/* SPH-DI fix disph/kdk. See doc/fix_disph_kdk.rst for the scheme.

   The state of particle i: its bin k_i, the tick K_i its velocity and energy are
   kicked to, the ticks B_i and E_i its step begins and ends at, the kicked canonical velocity w_i
   and energy e_i, and the force f_i and rate de_i of the start of its step. A sub-step goes from
   the present tick n to the next end of any step, n' = min_i E_i:

     initial_integrate: particles synchronised at n (B_i = K_i = n) start a step of
       2^(MAX_BIN - k_i) ticks: w_i = s(n) v_i + f_i/m_i K(n, mid_i),
       e_i = esph_i + de_i K(n, mid_i), K_i = mid_i, f_i and de_i kept;
       every particle: x_i += w_i D(n, n'), and its velocity and energy predicted
       at n' for the forces there: v_i = vest_i = [w_i + f_i/m_i K(K_i, n')] / s(n'),
       esph_i = e_i + de_i K(K_i, n')
     ... forces at n' ...
     final_integrate: particles whose step ends at n' (E_i = n') are kicked with
       the new force: w_i += f_i/m_i K(K_i, n'), v_i = w_i / s(n'), e_i += de_i
       K(K_i, n'), esph_i = e_i, K_i = n'
     end_of_step: their next bins (own limits, the grid at n', the limiter), n''

   With every particle in bin 0 this is the kick-drift-kick of one step whose forces
   see the energy predicted at the end of the step. K and D are int dt in a static
   box (this style) and the integrals of the expanding background in fix
   disph/cosmo (kick_factor, drift_factor, velocity_scale). */

#include "fix_disph_kdk.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "fix_disph_h.h"
#include "force.h"
#include "group.h"
#include "kspace.h"
#include "memory.h"
#include "modify.h"
#include "output.h"
#include "pair.h"
#include "timer.h"
#include "update.h"
#include "utils.h"

#include <algorithm>
#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;
using namespace FixConst;
using SPHDI::TimeBins;

namespace {
constexpr double BIG_DT = 1.0e300;
// the end counts as reached within this relative distance in time
constexpr double END_TOL = 1.0e-12;
// the global state in restart files (before what a derived style adds)
enum { G_T0, G_NOW, G_DT_MAX, G_STARTED, G_LANDING, G_UPDATES, G_SUBSTEPS, G_WAKEUPS, NGLOBAL };
// the deepest bin a run may ask for: the half step of a bin must be a whole tick
constexpr int DEEPEST_ALLOWED = TimeBins::MAX_BIN - 1;
}    // namespace

FixDISPHKDK::FixDISPHKDK(LAMMPS *lmp, int narg, char **arg) : FixDISPHKDK(lmp, narg, arg, Derived())
{
  for (int iarg = 3; iarg < narg; iarg += 2) {
    const std::string kw = arg[iarg];
    if (iarg + 1 >= narg) error->all(FLERR, "Fix {}: keyword '{}' needs a value", style, kw);
    if (!parse_keyword(kw, arg[iarg + 1]))
      error->all(FLERR, "Fix {}: unknown keyword '{}'", style, kw);
  }
  register_callbacks();
}

/* at the end of the constructor of the style: an error of its line leaves no
   callback behind (the destructor of a fix that was never added cannot remove one) */
void FixDISPHKDK::register_callbacks()
{
  atom->add_callback(Atom::GROW);
  atom->add_callback(Atom::RESTART);
  callbacks = true;
}

FixDISPHKDK::FixDISPHKDK(LAMMPS *lmp, int narg, char **arg, Derived) :
    Fix(lmp, narg, arg), cfl(0.3), accel_eta(0.0), dtmax_user(0.0), has_tend(false), tend(0.0),
    max_bin(0), levels(2), limiter_pass(PUSH), active_forces(false), kspace_sync(false),
    fix_h(nullptr), softening(nullptr), t0(0.0), dt_max(0.0), now(0), next(0), started(false),
    landing(false), stopped_run(false), updates(0.0), substeps(0.0), wakeups(0.0),
    too_deep_run(0.0), deepest(0), state(nullptr), callbacks(false)
{
  grow_arrays(atom->nmax);

  time_integrate      = 1;
  restart_global      = 1;
  restart_peratom     = 1;
  scalar_flag         = 1;
  vector_flag         = 1;
  size_vector         = NVECTOR;
  extscalar           = 0;
  extvector           = 0;
  global_freq         = 1;
  peratom_flag        = 1;
  size_peratom_cols   = 4;
  peratom_freq        = 1;
  dynamic_group_allow = 0;
  maxexchange         = NSTATE;
  comm_forward        = 1;
  comm_reverse        = 1;
}

FixDISPHKDK::~FixDISPHKDK()
{
  if (callbacks) {
    atom->delete_callback(id, Atom::GROW);
    atom->delete_callback(id, Atom::RESTART);
  }
  memory->destroy(state);
}

bool FixDISPHKDK::parse_keyword(const std::string &kw, const char *val, bool with_tend)
{
  auto number = [&]() {
    return utils::numeric(FLERR, val, false, lmp);
  };
  if (kw == "cfl") {
    cfl = number();
    if (!(cfl >= 0.0 && cfl <= 1.0))
      error->all(FLERR, "Fix {}: cfl must be in [0,1] (0: no CFL limit), got {}", style, val);
  } else if (kw == "accel") {
    accel_eta = number();
    if (!(accel_eta > 0.0)) error->all(FLERR, "Fix {}: accel ETA must be > 0, got {}", style, val);
  } else if (kw == "dtmax") {
    dtmax_user = number();
    if (!(dtmax_user > 0.0)) error->all(FLERR, "Fix {}: dtmax must be > 0, got {}", style, val);
  } else if (kw == "tend" && with_tend) {
    tend     = number();
    has_tend = true;
  } else if (kw == "bins") {
    max_bin = utils::is_integer(val) ? utils::inumeric(FLERR, val, false, lmp) : -1;
    if (max_bin < 0 || max_bin > DEEPEST_ALLOWED)
      error->all(FLERR, "Fix {}: bins must be an integer in [0,{}] (the deepest bin), got {}",
                 style, DEEPEST_ALLOWED, val);
  } else if (kw == "limiter") {
    if (strcmp(val, "no") == 0)
      levels = -1;
    else {
      levels = utils::is_integer(val) ? utils::inumeric(FLERR, val, false, lmp) : -1;
      if (levels < 0)
        error->all(FLERR, "Fix {}: limiter must be an integer >= 0 (bins) or no, got {}", style,
                   val);
    }
  } else if (kw == "limitpass") {
    if (strcmp(val, "push") != 0 && strcmp(val, "gather") != 0)
      error->all(FLERR, "Fix {}: limitpass must be push or gather, got {}", style, val);
    limiter_pass = strcmp(val, "push") == 0 ? PUSH : GATHER;
  } else if (kw == "kspace") {
    if (strcmp(val, "substep") != 0 && strcmp(val, "sync") != 0)
      error->all(FLERR, "Fix {}: kspace must be substep or sync, got {}", style, val);
    kspace_sync = strcmp(val, "sync") == 0;
  } else if (kw == "forces") {
    if (strcmp(val, "all") != 0 && strcmp(val, "active") != 0)
      error->all(FLERR, "Fix {}: forces must be all or active, got {}", style, val);
    active_forces = strcmp(val, "active") == 0;
  } else {
    return false;
  }
  bins = TimeBins(max_bin);
  return true;
}

void FixDISPHKDK::grow_arrays(int nmax)
{
  // the new rows zeroed: the drift reads FLONG (times 0 without kspace sync), and
  // uninitialised memory there can be a NaN that 0 times it keeps
  const int old = state ? grown : 0;
  memory->grow(state, nmax, NSTATE, "disph/kdk:state");
  for (int i = old; i < nmax; i++)
    for (int k = 0; k < NSTATE; k++) state[i][k] = 0.0;
  grown      = nmax;
  array_atom = state;
}

void FixDISPHKDK::copy_arrays(int i, int j, int)
{
  for (int k = 0; k < NSTATE; k++) state[j][k] = state[i][k];
}

int FixDISPHKDK::pack_exchange(int i, double *buf)
{
  for (int k = 0; k < NSTATE; k++) buf[k] = state[i][k];
  return NSTATE;
}

int FixDISPHKDK::unpack_exchange(int nlocal, double *buf)
{
  for (int k = 0; k < NSTATE; k++) state[nlocal][k] = buf[k];
  return NSTATE;
}

int FixDISPHKDK::pack_restart(int i, double *buf)
{
  buf[0] = NSTATE + 1;
  for (int k = 0; k < NSTATE; k++) buf[1 + k] = state[i][k];
  return NSTATE + 1;
}

void FixDISPHKDK::unpack_restart(int nlocal, int nth)
{
  double **extra = atom->extra;
  int m          = 0;
  for (int i = 0; i < nth; i++) m += static_cast<int>(extra[nlocal][m]);
  for (int k = 0; k < NSTATE; k++) state[nlocal][k] = extra[nlocal][m + 1 + k];
}

int FixDISPHKDK::size_restart(int)
{
  return NSTATE + 1;
}

int FixDISPHKDK::maxsize_restart()
{
  return NSTATE + 1;
}

// the limiter's bins of the ghost atoms
int FixDISPHKDK::pack_forward_comm(int n, int *list, double *buf, int, int *)
{
  for (int k = 0; k < n; k++) buf[k] = limited[list[k]];
  return n;
}

void FixDISPHKDK::unpack_forward_comm(int n, int first, double *buf)
{
  for (int k = 0; k < n; k++) limited[first + k] = static_cast<int>(buf[k]);
}

// the bounds pushed to ghost atoms, to their owners (the largest of them)
int FixDISPHKDK::pack_reverse_comm(int n, int first, double *buf)
{
  for (int k = 0; k < n; k++) buf[k] = limited[first + k];
  return n;
}

void FixDISPHKDK::unpack_reverse_comm(int n, int *list, double *buf)
{
  for (int k = 0; k < n; k++) {
    const int i    = list[k];
    const int need = static_cast<int>(buf[k]);
    if (need <= limited[i]) continue;
    limited[i] = need;    // (a ghost that passes it on to its owner in a later swap)
    if (i < atom->nlocal && need - levels > 0) to_push.push_back(i);
  }
}

double FixDISPHKDK::memory_usage()
{
  return static_cast<double>(atom->nmax) * NSTATE * sizeof(double);
}

int FixDISPHKDK::setmask()
{
  return INITIAL_INTEGRATE | FINAL_INTEGRATE | END_OF_STEP;
}

void FixDISPHKDK::init()
{
  for (const char *other : {"^sph$", "^sph/stationary$", "^disph/dt$", "^nve", "^nvt", "^npt"})
    if (!modify->get_fix_by_style(other).empty())
      error->all(FLERR,
                 "Fix {} integrates the particles and sets the time step itself: remove fix {}",
                 style, modify->get_fix_by_style(other)[0]->style);
  if (modify->get_fix_by_style("^disph/kdk$").size() +
          modify->get_fix_by_style("^disph/cosmo$").size() !=
      1)
    error->all(FLERR, "Fix {}: only one fix disph/kdk or disph/cosmo may be defined", style);

  fix_h      = nullptr;
  auto fixes = modify->get_fix_by_style("^disph/h$");
  if (!fixes.empty()) {
    fix_h = dynamic_cast<FixDISPHH *>(fixes[0]);
    if (cfl > 0.0) fix_h->request_signal_velocity();
  }
  softening = nullptr;
  int dim   = -1;
  if (force->pair) {
    auto *soft = static_cast<double **>(force->pair->extract("softening", dim));
    if (soft && dim == 2) softening = soft;
  }
  if (kspace_sync && !force->kspace)
    error->all(FLERR, "Fix {}: kspace sync needs a kspace style", style);
  if (kspace_sync && force->kspace->compute_flag)
    error->all(FLERR,
               "Fix {}: kspace sync computes the kspace force itself at the full "
               "synchronisations: add kspace_modify compute no",
               style);
  if (accel_eta > 0.0 && !softening)
    error->all(FLERR,
               "Fix {}: keyword accel needs a gravity pair style with a softening length "
               "(grav/cut or grav/long)",
               style);
}

double FixDISPHKDK::mass(int i) const
{
  return atom->rmass_flag ? atom->rmass[i] : atom->mass[atom->type[i]];
}

/* the first setup of this fix: every particle synchronised at tick 0, the present
   LAMMPS time */
void FixDISPHKDK::start_state()
{
  t0      = update->atime + (update->ntimestep - update->atimestep) * update->dt;
  now     = 0;
  started = true;
}

bool FixDISPHKDK::at_end() const
{
  return has_tend && now == 0 && t0 >= tend - END_TOL * std::fabs(tend);
}

void FixDISPHKDK::setup(int)
{
  kick_cache.clear();
  too_deep_run = 0.0;
  if (!started) start_state();
  if (at_end()) {
    if (update->nsteps > 0) report_end(true);
    stop_run();
    return;
  }
  if (now == 0) {    // a full synchronisation: every particle starts a step
    for (int i = 0; i < atom->nlocal; i++)
      state[i][KICKED] = state[i][END] = state[i][BEGIN] = state[i][BIN] = 0.0;
    if (kspace_sync) long_range_force();
    schedule();
    return;
  }
  // mid-way through the steps of the bins (a restart, a run after a run): the plan stands
  double lo = BIG_DT;
  for (int i = 0; i < atom->nlocal; i++)
    if (atom->mask[i] & groupbit) lo = std::min(lo, state[i][END]);
  double glo;
  MPI_Allreduce(&lo, &glo, 1, MPI_DOUBLE, MPI_MIN, world);
  next = static_cast<IntTime>(glo);
  set_dt(time_span(now, next));
  substep_planned(now, next);
  energies_at_end();
}

/* the step particle i wants now: the CFL limit of fix disph/h (the one Courant
   limit of the package) and the acceleration limit (with a softening) */
double FixDISPHKDK::wanted_step(int i) const
{
  double dt = BIG_DT;
  if (fix_h && cfl > 0.0 && fix_h->is_gas(i)) {
    const double c = fix_h->courant_limit(i, cfl);
    if (c < FixDISPHH::NO_COURANT_LIMIT) dt = c;
  }
  if (softening && accel_eta > 0.0) {
    // the whole force: with kspace sync plus the kspace force of the last full
    // synchronisation
    double fi[3];
    for (int k = 0; k < 3; k++) fi[k] = atom->f[i][k] + (kspace_sync ? state[i][FLONG + k] : 0.0);
    const double fmag = force->ftm2v * std::sqrt(fi[0] * fi[0] + fi[1] * fi[1] + fi[2] * fi[2]);
    const double eps  = softening[atom->type[i]][atom->type[i]];
    if (fmag > 0.0 && eps > 0.0)
      dt = std::min(dt, accel_eta * std::sqrt(eps * acceleration_scale() * mass(i) / fmag));
  }
  return dt;
}

/* dt_max at a full synchronisation: the largest step any particle wants, but no more
   than 2^bins times the smallest (so that every particle has a bin), dtmax, the
   bound of a derived style, landing on tend (two equal steps rather than a sliver) */
void FixDISPHKDK::choose_full_step()
{
  double local[2] = {BIG_DT, 0.0};    // min, -max over the finite wishes
  for (int i = 0; i < atom->nlocal; i++) {
    if (!(atom->mask[i] & groupbit) || !(wanted[i] < BIG_DT)) continue;
    local[0] = std::min(local[0], wanted[i]);
    local[1] = std::max(local[1], wanted[i]);
  }
  local[1] = -local[1];
  double global[2];
  MPI_Allreduce(local, global, 2, MPI_DOUBLE, MPI_MIN, world);
  const double lo = global[0], hi = -global[1];
  double dt = hi > 0.0 ? std::min(hi, std::ldexp(lo, max_bin)) : BIG_DT;
  if (dtmax_user > 0.0) dt = std::min(dt, dtmax_user);
  dt = bound_full_step(dt);
  if (!(dt < BIG_DT))
    error->all(FLERR,
               "Fix {}: nothing limits the time step (no particle has a CFL or acceleration "
               "limit): give dtmax",
               style);
  landing = false;
  if (has_tend) {
    const double remaining = tend - t0;
    if (remaining <= dt) {
      dt      = remaining;
      landing = true;
    } else if (remaining < 2.0 * dt)
      dt = 0.5 * remaining;
  }
  dt_max = dt;
}

/* the bins of the particles synchronised at the present tick, the limiter, and the
   sub-step to the next end of a step */
void FixDISPHKDK::schedule()
{
  const int nlocal = atom->nlocal;
  const int *mask  = atom->mask;
  const double n   = static_cast<double>(now);
  kick_cache.clear();
  wanted.assign(nlocal, BIG_DT);
  // synchronised: the step ended now (or none has begun)
  for (int i = 0; i < nlocal; i++)
    if ((mask[i] & groupbit) && state[i][END] == n) wanted[i] = wanted_step(i);
  if (now == 0) choose_full_step();
  double too_deep = 0.0;
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit) || state[i][END] != n) continue;
    bool deep   = false;
    const int k = bins.next_bin(bins.bin_for(wanted[i], dt_max, &deep), now);
    if (deep) too_deep += 1.0;
    state[i][BIN]   = k;
    state[i][BEGIN] = n;
    state[i][END]   = static_cast<double>(now + TimeBins::ticks(k));
  }
  if (levels >= 0 && max_bin > 0 && fix_h) limit_neighbors();

  double local[3] = {BIG_DT, 0.0, too_deep};    // min E_i, -deepest, clamped
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    local[0] = std::min(local[0], state[i][END]);
    local[1] = std::min(local[1], -state[i][BIN]);
  }
  double global[2];
  MPI_Allreduce(local, global, 2, MPI_DOUBLE, MPI_MIN, world);
  double clamped;
  MPI_Allreduce(&local[2], &clamped, 1, MPI_DOUBLE, MPI_SUM, world);
  if (!(global[0] < BIG_DT))
    error->all(FLERR, "Fix {}: the group {} has no atoms", style, group->names[igroup]);
  next    = static_cast<IntTime>(global[0]);
  deepest = static_cast<int>(-global[1]);
  if (clamped > 0.0) {
    if (too_deep_run == 0.0 && comm->me == 0)
      error->warning(FLERR,
                     "Fix {}: {} particles need a step below the deepest bin {} (dt_max {:.6g} "
                     "/ 2^{}) at step {}: they take that bin's step; use a larger bins "
                     "(further occurrences counted)",
                     style, clamped, max_bin, dt_max, max_bin, update->ntimestep);
    too_deep_run += clamped;
  }
  set_dt(time_span(now, next));
  substep_planned(now, next);
  kick_cache.clear();    // the factors of a derived style may depend on the plan
  energies_at_end();
}

/* Saitoh & Makino (2009): no particle's step more than 2^levels times that of a
   neighbor (r < max(2h_i, 2h_j)): k_i >= max_j k_j - levels, applied until no bin
   changes (a raised bin may bound the neighbors of its own neighbors). The bins
   this gives are the smallest that satisfy the rule for every pair (the bounds only
   raise bins), found by pushing or by gathering (limitpass). Then a particle
   synchronised now takes the smaller step at once; one in the middle of its step is
   woken: its step ends at the first tick on the grid of the smaller one (it is
   kicked there with the force of that time). */
void FixDISPHKDK::limit_neighbors()
{
  const int nlocal = atom->nlocal;
  const int nall   = nlocal + atom->nghost;
  limited.assign(nall, 0);
  for (int i = 0; i < nlocal; i++)
    if ((atom->mask[i] & groupbit) && fix_h->is_gas(i))
      limited[i] = static_cast<int>(state[i][BIN]);
  comm->forward_comm(this, 1);
  if (limiter_pass == PUSH)
    limit_by_pushing();
  else
    limit_by_gathering();

  const double n     = static_cast<double>(now);
  double woken_local = 0.0;
  for (int i = 0; i < nlocal; i++) {
    if (!(atom->mask[i] & groupbit) || !fix_h->is_gas(i)) continue;
    const int need = limited[i];
    if (state[i][BIN] >= need) continue;
    state[i][BIN] = need;
    if (state[i][BEGIN] == n)    // its step begins now
      state[i][END] = static_cast<double>(now + TimeBins::ticks(need));
    else {
      wake(i, need);
      woken_local += 1.0;
    }
  }
  double woken;
  MPI_Allreduce(&woken_local, &woken, 1, MPI_DOUBLE, MPI_SUM, world);
  wakeups += woken;
}

/* every gas particle takes the largest bound of its neighbors, the bins are sent
   to the ghosts, until no bin changes: a pass over all pairs and a forward
   communication per round (the reference of limit_by_pushing) */
void FixDISPHKDK::limit_by_gathering()
{
  const SPHDI::SupportNeighborList &list = fix_h->support_neighbors();
  double **x                             = atom->x;
  const double *h                        = fix_h->h;
  const int nlocal                       = atom->nlocal;
  fix_h->support_rows_all();    // (forces active: the list has the active rows only)
  for (int pass = 0;; pass++) {
    double changed = 0.0;
    for (int i = 0; i < nlocal; i++) {
      if (!(atom->mask[i] & groupbit) || !fix_h->is_gas(i)) continue;
      const int *jlist = list.neighbors(i);
      const int jnum   = list.count(i);
      int nb_max       = 0;
      for (int jj = 0; jj < jnum; jj++) {
        const int j     = jlist[jj];
        const double dx = x[i][0] - x[j][0], dy = x[i][1] - x[j][1], dz = x[i][2] - x[j][2];
        const double reach = SPHDI::Kernel::support * std::max(h[i], h[j]);
        if (dx * dx + dy * dy + dz * dz < reach * reach) nb_max = std::max(nb_max, limited[j]);
      }
      if (limited[i] >= nb_max - levels) continue;
      limited[i] = nb_max - levels;
      changed += 1.0;
    }
    double any;
    MPI_Allreduce(&changed, &any, 1, MPI_DOUBLE, MPI_SUM, world);
    if (any == 0.0) break;
    if (pass > 2 * TimeBins::MAX_BIN)
      error->all(FLERR, "Fix {}: the limiter did not settle at step {}", style, update->ntimestep);
    comm->forward_comm(this, 1);
  }
}

/* only a particle deeper than `levels` bins can bound a neighbor: each such owned
   particle raises its neighbors (owned and ghost) to its bin - levels, a raised
   owned particle pushes in turn; the bounds of the ghosts go to their owners
   (reverse communication, the largest), who push on, until no bound is left. The
   work follows the deep particles and their neighbors, not all pairs */
void FixDISPHKDK::limit_by_pushing()
{
  const SPHDI::SupportNeighborList &list = fix_h->support_neighbors();
  double **x                             = atom->x;
  const double *h                        = fix_h->h;
  const int nlocal                       = atom->nlocal;
  to_push.clear();
  for (int i = 0; i < nlocal; i++)
    if ((atom->mask[i] & groupbit) && fix_h->is_gas(i) && limited[i] - levels > 0)
      to_push.push_back(i);
  // forces active: the list has the rows of the active particles only; those of the
  // others are searched when they push (the first ones here, in threads)
  fix_h->support_rows(to_push.data(), static_cast<int>(to_push.size()));
  for (int round = 0;; round++) {
    double ghosts_raised = 0.0;
    while (!to_push.empty()) {
      const int j = to_push.back();
      to_push.pop_back();
      if (!list.has_row(j)) fix_h->support_rows(&j, 1);
      const int bound  = limited[j] - levels;
      const int *ilist = list.neighbors(j);
      const int inum   = list.count(j);
      for (int ii = 0; ii < inum; ii++) {
        const int i = ilist[ii];
        if (limited[i] >= bound) continue;
        const double dx = x[i][0] - x[j][0], dy = x[i][1] - x[j][1], dz = x[i][2] - x[j][2];
        const double reach = SPHDI::Kernel::support * std::max(h[i], h[j]);
        if (dx * dx + dy * dy + dz * dz >= reach * reach) continue;
        limited[i] = bound;
        if (i >= nlocal)
          ghosts_raised += 1.0;
        else if (bound - levels > 0)
          to_push.push_back(i);
      }
    }
    double any;
    MPI_Allreduce(&ghosts_raised, &any, 1, MPI_DOUBLE, MPI_SUM, world);
    if (any == 0.0) break;
    if (round > 2 * TimeBins::MAX_BIN)
      error->all(FLERR, "Fix {}: the limiter did not settle at step {}", style, update->ntimestep);
    comm->reverse_comm(this, 1);    // raises owners, to_push gets those to push on
  }
}

/* kspace sync: the kspace force at the present positions into f_long (the forces
   of f are kept as they are), with its energy for the thermo output of the step */
void FixDISPHKDK::long_range_force()
{
  const int nlocal = atom->nlocal;
  double **f       = atom->f;
  std::vector<double> kept(3 * static_cast<size_t>(nlocal));
  for (int i = 0; i < nlocal; i++)
    for (int k = 0; k < 3; k++) {
      kept[3 * i + k] = f[i][k];
      f[i][k]         = 0.0;
    }
  force->kspace->compute(1, 0);
  for (int i = 0; i < nlocal; i++)
    for (int k = 0; k < 3; k++) {
      state[i][FLONG + k] = f[i][k];
      f[i][k]             = kept[3 * i + k];
    }
}

/* kspace sync: every particle's velocity kicked with the long-range force over the
   ticks lo .. hi (at a full synchronisation, where every v is the end-of-step one) */
void FixDISPHKDK::long_range_kick(IntTime lo, IntTime hi)
{
  double **v         = atom->v;
  const double k     = kick(lo, hi) * force->ftm2v;
  const double scale = velocity_scale(hi == TICKS ? TICKS : 0);
  for (int i = 0; i < atom->nlocal; i++) {
    if (!(atom->mask[i] & groupbit)) continue;
    const double minv = 1.0 / mass(i);
    for (int d = 0; d < 3; d++) v[i][d] += k * minv * state[i][FLONG + d] / scale;
  }
}

/* particle i, in the middle of its step, ends it at the first tick after now on
   the grid of bin k: its step is then [B_i, E_i'], whose middle is M' = (B_i + E_i')/2,
   so the first half kick (with the force and rate of the start of the step) is
   taken back to M' (or extended to it), and the second one goes from M' to E_i'
   with the force there. Only the drift since B_i used the velocity of the old
   middle. The predicted velocity and energy of now do not change. */
void FixDISPHKDK::wake(int i, int k)
{
  double *st        = state[i];
  const IntTime end = std::min(static_cast<IntTime>(st[END]), TimeBins::woken_step_end(now, k));
  const IntTime mid = (static_cast<IntTime>(st[BEGIN]) + end) / 2;
  const double kk   = kick(static_cast<IntTime>(st[KICKED]), mid) * force->ftm2v;
  const double minv = 1.0 / mass(i);
  for (int d = 0; d < 3; d++) st[W + d] += kk * minv * st[F + d];
  if (atom->esph_flag && fix_h->is_gas(i)) st[EKICK] += kk * st[DESPH];
  st[KICKED] = static_cast<double>(mid);
  st[END]    = static_cast<double>(end);
}

double FixDISPHKDK::kick(IntTime lo, IntTime hi)
{
  for (const Factor &k : kick_cache)
    if (k.lo == lo && k.hi == hi) return k.value;
  const double value = kick_factor(lo, hi);
  kick_cache.push_back({lo, hi, value});
  return value;
}

void FixDISPHKDK::initial_integrate(int)
{
  // kspace sync: the first half of the long-range kick, over the first half of the
  // largest step (before the particles' own first kicks, which read w from v)
  if (kspace_sync && now == 0) long_range_kick(0, TICKS / 2);
  double **x          = atom->x;
  double **v          = atom->v;
  double **f          = atom->f;
  double **vest       = atom->vest;
  double *esph        = atom->esph;
  const double *desph = atom->desph;
  const int *mask     = atom->mask;
  const bool sph      = fix_h && atom->esph_flag && atom->vest_flag;
  const double ftm2v  = force->ftm2v;
  const double drift  = drift_factor(now, next);
  const double s_now  = velocity_scale(now);
  const double inv_s  = 1.0 / velocity_scale(next);
  const double n      = static_cast<double>(now);
  const double kl     = kspace_sync ? kick(TICKS / 2, next) * ftm2v : 0.0;
  for (int i = 0; i < atom->nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    double *st        = state[i];
    const double minv = 1.0 / mass(i);
    const bool gas    = sph && fix_h->is_gas(i);
    if (st[BEGIN] == n && st[KICKED] == n) {    // the start of its step: the first half kick
      const IntTime mid = now + (static_cast<IntTime>(st[END]) - now) / 2;
      const double k1   = kick(now, mid) * ftm2v;
      for (int k = 0; k < 3; k++) {
        st[F + k] = f[i][k];
        st[W + k] = s_now * v[i][k] + k1 * minv * f[i][k];
      }
      if (gas) {
        st[DESPH] = desph[i];
        st[EKICK] = esph[i] + k1 * desph[i];
      }
      st[KICKED] = static_cast<double>(mid);
    }
    // drifted, and predicted at the next tick for the forces there (with kspace
    // sync also the kspace force, kicked to the middle of the largest step)
    const double kp = kick(static_cast<IntTime>(st[KICKED]), next) * ftm2v;
    for (int k = 0; k < 3; k++) {
      x[i][k] += st[W + k] * drift;
      v[i][k] = (st[W + k] + kp * minv * st[F + k] + kl * minv * st[FLONG + k]) * inv_s;
      if (gas) vest[i][k] = v[i][k];
    }
    if (gas) esph[i] = st[EKICK] + kp * st[DESPH];
  }
}

void FixDISPHKDK::final_integrate()
{
  double **v          = atom->v;
  double **f          = atom->f;
  double *esph        = atom->esph;
  const double *desph = atom->desph;
  const int *mask     = atom->mask;
  const bool sph      = fix_h && atom->esph_flag;
  const double ftm2v  = force->ftm2v;
  const double inv_s  = 1.0 / velocity_scale(next);
  const double nx     = static_cast<double>(next);
  double active = 0.0, corrected = 0.0;
  for (int i = 0; i < atom->nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    double *st = state[i];
    if (st[END] != nx) continue;
    const double minv = 1.0 / mass(i);
    const double k2   = kick(static_cast<IntTime>(st[KICKED]), next) * ftm2v;
    for (int k = 0; k < 3; k++) {
      st[W + k] += k2 * minv * f[i][k];
      v[i][k] = st[W + k] * inv_s;
    }
    if (sph && fix_h->is_gas(i)) {
      st[EKICK] += k2 * desph[i];
      corrected += st[EKICK] - esph[i];
      esph[i] = st[EKICK];
    }
    st[KICKED] = nx;
    active += 1.0;
  }
  // kspace sync: the long-range force of the end of the largest step and its second
  // half kick (every particle is at the end of its step there)
  if (kspace_sync && next == TICKS) {
    long_range_force();
    long_range_kick(TICKS / 2, TICKS);
  }
  double total;
  MPI_Allreduce(&active, &total, 1, MPI_DOUBLE, MPI_SUM, world);
  updates += total;
  // pair disph tallied the thermal energy with the predicted esph: the energy of this
  // step's end is that plus the correction of the second kick
  if (force->pair && force->pair->eflag_global) force->pair->eng_vdwl += corrected;
}

void FixDISPHKDK::end_of_step()
{
  now = next;
  substeps += 1.0;
  substep_done();
  if (now == TICKS) {    // a full synchronisation: the timeline starts again
    t0  = time_at(TICKS);
    now = 0;
    for (int i = 0; i < atom->nlocal; i++) state[i][KICKED] = state[i][END] = state[i][BEGIN] = 0.0;
    if (landing) {
      update->atime     = t0;
      update->atimestep = update->ntimestep;
      report_end(false);
      stop_run();
      thermo_at_end();
      return;
    }
  }
  schedule();
}

void FixDISPHKDK::report_end(bool at_setup)
{
  if (comm->me != 0) return;
  if (at_setup)
    error->warning(FLERR, "Fix {}: the time {} is already at tend = {}: no step", style, t0, tend);
  else
    utils::logmesg(lmp, "Fix {}: reached tend = {} at step {}: run stopped\n", style, tend,
                   update->ntimestep);
}

/* the protocol of fix dt/reset; the LAMMPS time is that of the present tick */
void FixDISPHKDK::set_dt(double dt)
{
  update->atime      = time_at(now);
  update->atimestep  = update->ntimestep;
  update->dt         = dt;
  update->dt_default = 0;
  if (force->pair) force->pair->reset_dt();
  for (auto &ifix : modify->get_fix_list()) ifix->reset_dt();
  output->reset_dt();
}

/* the coming sub-step ends the run on tend: its energies are tallied for the thermo
   row thermo_at_end gives it (also when it is the first step of a run: LAMMPS'
   output set-up, after the fixes' set-up, resets the thermo schedule but keeps the
   steps of the computes) */
void FixDISPHKDK::energies_at_end()
{
  if (landing && next == TICKS) modify->addstep_compute(update->ntimestep + 1);
}

/* this step ended the run on tend: it prints its thermo row, as the last step of a
   run that ends on its step count does (its energy computes were scheduled for it
   when it was planned: energies_at_end); end_of_step comes before LAMMPS' output of
   the step */
void FixDISPHKDK::thermo_at_end()
{
  output->next_thermo = update->ntimestep;
  output->next        = std::min(output->next, output->next_thermo);
}

/* end the run after this step, as fix halt does (the timeout flag of the run loop) */
void FixDISPHKDK::stop_run()
{
  timer->force_timeout();
  stopped_run = true;
}

/* the flag would end every later run at once: restore it (a timeout the user set
   with the timer command keeps its original value) */
void FixDISPHKDK::post_run()
{
  if (stopped_run) timer->reset_timeout();
  stopped_run = false;
  if (too_deep_run > 0.0 && comm->me == 0)
    error->warning(FLERR,
                   "Fix {}: {} particle-steps needed a step below the deepest bin {} in this run",
                   style, too_deep_run, max_bin);
}

double FixDISPHKDK::compute_scalar()
{
  return updates;
}

/* particle-updates, sub-steps, dt_max, the deepest bin occupied, wake-ups, the tick */
double FixDISPHKDK::compute_vector(int n)
{
  switch (n) {
    case UPDATES:
      return updates;
    case SUBSTEPS:
      return substeps;
    case DT_MAX:
      return dt_max;
    case DEEPEST:
      return deepest;
    case WAKEUPS:
      return wakeups;
    default:
      return static_cast<double>(now);
  }
}

void FixDISPHKDK::write_restart(FILE *fp)
{
  if (comm->me != 0) return;
  std::vector<double> list(NGLOBAL);
  list[G_T0]       = t0;
  list[G_NOW]      = static_cast<double>(now);
  list[G_DT_MAX]   = dt_max;
  list[G_STARTED]  = started ? 1.0 : 0.0;
  list[G_LANDING]  = landing ? 1.0 : 0.0;
  list[G_UPDATES]  = updates;
  list[G_SUBSTEPS] = substeps;
  list[G_WAKEUPS]  = wakeups;
  save_extra(list);
  const int size = static_cast<int>(list.size() * sizeof(double));
  fwrite(&size, sizeof(int), 1, fp);
  fwrite(list.data(), sizeof(double), list.size(), fp);
}

void FixDISPHKDK::restart(char *buf)
{
  double list[NGLOBAL];
  std::memcpy(list, buf, sizeof(list));
  t0       = list[G_T0];
  now      = static_cast<IntTime>(list[G_NOW]);
  dt_max   = list[G_DT_MAX];
  started  = list[G_STARTED] == 1.0;
  landing  = list[G_LANDING] == 1.0;
  updates  = list[G_UPDATES];
  substeps = list[G_SUBSTEPS];
  wakeups  = list[G_WAKEUPS];
  restore_extra(buf + sizeof(list));
  update->atime     = time_at(now);
  update->atimestep = update->ntimestep;
}
