/* SPH-DI fix disph/h. See doc/fix_disph_h.rst for the constraint and the sums. */

#include "fix_disph_h.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "fix_disph_kdk.h"
#include "force.h"
#include "group.h"
#include "memory.h"
#include "modify.h"
#include "neighbor.h"
#include "output.h"
#include "pair_disph.h"
#include "sphdi_lattice.h"
#include "sphdi_threads.h"
#include "update.h"
#include "utils.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <iterator>
#include <vector>

using namespace LAMMPS_NS;
using namespace FixConst;
using SPHDI::Kernel;

namespace {
enum { COMM_SUMS, COMM_VEST, COMM_H };    // COMM_VEST: vest and esph
constexpr int MAX_LIST_PASSES = 6;
// particles per block of the threaded solve
constexpr int SOLVE_BLOCK = 64;
// ghost-cutoff growths within one force evaluation before the run stops
constexpr int MAX_GROWTHS = 30;

// the per-step arrays: sized for owned and ghost atoms (ghosts: the pair terms of
// ghost atoms need them), or for owned atoms only
struct StepArray {
  double *FixDISPHH::*member;
  const char *name;
  bool ghosts;
};
const StepArray STEP_ARRAYS[] = {
    {&FixDISPHH::y, "disph/h:y", true},
    {&FixDISPHH::grad_h_factor, "disph/h:grad_h_factor", true},
    {&FixDISPHH::balsara, "disph/h:balsara", true},
    {&FixDISPHH::yt, "disph/h:yt", false},
    {&FixDISPHH::number_density, "disph/h:number_density", false},
    {&FixDISPHH::divv, "disph/h:divv", false},
    {&FixDISPHH::curlv, "disph/h:curlv", false},
    {&FixDISPHH::signal_velocity, "disph/h:signal_velocity", false},
    {&FixDISPHH::neighbors, "disph/h:neighbors", false},
    {&FixDISPHH::x_weight, "disph/h:x_weight", true},
    {&FixDISPHH::xt_weight, "disph/h:xt_weight", true},
    {&FixDISPHH::sound_speed, "disph/h:sound_speed", true},
};
}    // namespace

FixDISPHH::FixDISPHH(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), h(nullptr), dlnh_dt(nullptr), history(nullptr), alpha(nullptr),
    divv_prev(nullptr), y(nullptr), grad_h_factor(nullptr), balsara(nullptr), yt(nullptr),
    number_density(nullptr), divv(nullptr), curlv(nullptr), signal_velocity(nullptr),
    neighbors(nullptr), x_weight(nullptr), xt_weight(nullptr), sound_speed(nullptr), saved(nullptr),
    tol(1.0e-4), hmin(0.0), hmax_user(0.0), hgrow(1.1), maxiter(50), maxfail(0.01), cflcheck(1.0),
    hcap(0.0), want_signal_velocity(0), comm_mode(COMM_SUMS), pair(nullptr), integrator(nullptr),
    nmax_step(0), list_ncalls(-1), list_margin(0.05), interacting_pairs(0), mean_iterations(0.0),
    list_seconds(0.0), solve_seconds(0.0)
{
  all_gas = igroup == 0;
  if (narg < 4) error->all(FLERR, "Illegal fix disph/h command: fix ID group disph/h NNGB ...");
  if (!atom->esph_flag || !atom->rho_flag || !atom->vest_flag)
    error->all(FLERR, "Fix disph/h requires atom attributes esph, rho and vest (atom_style sph)");

  nngb = utils::numeric(FLERR, arg[3], false, lmp);
  if (!(nngb > 0.0)) error->all(FLERR, "Fix disph/h: NNGB must be > 0, got {}", arg[3]);

  int iarg = 4;
  while (iarg < narg) {
    const std::string kw = arg[iarg];
    if (iarg + 1 >= narg) error->all(FLERR, "Fix disph/h: keyword '{}' needs a value", kw);
    const char *val = arg[iarg + 1];
    if (kw == "tol") {
      tol = utils::numeric(FLERR, val, false, lmp);
      if (!(tol > 0.0 && tol < 1.0))
        error->all(FLERR, "Fix disph/h: tol must be in (0,1), got {}", val);
    } else if (kw == "hmin") {
      hmin = utils::numeric(FLERR, val, false, lmp);
      if (hmin < 0.0) error->all(FLERR, "Fix disph/h: hmin must be >= 0, got {}", val);
    } else if (kw == "hmax") {
      hmax_user = utils::numeric(FLERR, val, false, lmp);
      if (!(hmax_user > 0.0)) error->all(FLERR, "Fix disph/h: hmax must be > 0, got {}", val);
    } else if (kw == "hgrow") {
      hgrow = utils::numeric(FLERR, val, false, lmp);
      if (!(hgrow >= 1.0)) error->all(FLERR, "Fix disph/h: hgrow must be >= 1, got {}", val);
    } else if (kw == "maxfail") {
      maxfail = utils::numeric(FLERR, val, false, lmp);
      if (!(maxfail >= 0.0 && maxfail <= 1.0))
        error->all(FLERR, "Fix disph/h: maxfail must be in [0,1], got {}", val);
    } else if (kw == "cflcheck") {
      cflcheck = utils::numeric(FLERR, val, false, lmp);
      if (cflcheck < 0.0) error->all(FLERR, "Fix disph/h: cflcheck must be >= 0, got {}", val);
    } else if (kw == "maxiter") {
      maxiter = utils::inumeric(FLERR, val, false, lmp);
      if (maxiter < 1) error->all(FLERR, "Fix disph/h: maxiter must be >= 1, got {}", val);
    } else if (kw == "overflow") {
      const std::string mode = val;
      if (mode != "error" && mode != "clamp")
        error->all(FLERR, "Fix disph/h: overflow must be error or clamp, got {}", val);
      overflow_clamp = mode == "clamp";
    } else if (kw == "predict") {
      predict = utils::logical(FLERR, val, false, lmp) == 1;
    } else if (kw == "rows") {
      const std::string mode = val;
      if (mode != "needed" && mode != "all")
        error->all(FLERR, "Fix disph/h: rows must be needed or all, got {}", val);
      all_rows = mode == "all";
    } else if (kw == "kappamax") {
      kappamax = utils::numeric(FLERR, val, false, lmp);
      if (!(kappamax > 1.0)) error->all(FLERR, "Fix disph/h: kappamax must be > 1, got {}", val);
    } else {
      error->all(FLERR, "Fix disph/h: unknown keyword '{}'", kw);
    }
    iarg += 2;
  }
  if (hmax_user > 0.0 && hmin >= hmax_user)
    error->all(FLERR, "Fix disph/h: hmin {} must be smaller than hmax {}", hmin, hmax_user);

  restart_peratom  = 1;
  create_attribute = 1;
  force_reneighbor = 1;    // a reneighbor is asked for when the ghost cutoff must grow
  next_reneighbor  = -1;
  maxexchange      = NEXCHANGE + NSAVED - 1;
  comm_forward     = 5;
  vector_flag      = 1;
  size_vector      = VECTOR_LENGTH;
  extvector        = 0;
  global_freq      = 1;

  grow_arrays(atom->nmax);
  atom->add_callback(Atom::GROW);
  atom->add_callback(Atom::RESTART);
  for (int i = 0; i < atom->nlocal; i++) set_arrays(i);
}

FixDISPHH::~FixDISPHH()
{
  atom->delete_callback(id, Atom::GROW);
  atom->delete_callback(id, Atom::RESTART);
  memory->destroy(h);
  memory->destroy(dlnh_dt);
  memory->destroy(history);
  memory->destroy(alpha);
  memory->destroy(divv_prev);
  memory->destroy(saved);
  for (const auto &a : STEP_ARRAYS) memory->destroy(this->*a.member);
}

int FixDISPHH::setmask()
{
  return PRE_EXCHANGE | PRE_FORCE | PRE_REVERSE | MIN_PRE_FORCE | END_OF_STEP;
}

/* LAMMPS' own check of the positions (domain->pbc) names no atom: look first, on
   the steps where atoms are exchanged */
void FixDISPHH::setup_pre_exchange()
{
  check_particle_state();
}

void FixDISPHH::pre_exchange()
{
  check_particle_state();
  if (next_reneighbor == update->ntimestep && limit_can_grow()) grow_limit(hmax_now);
}

void FixDISPHH::init()
{
  pair = dynamic_cast<PairDISPH *>(force->pair_match("^disph$", 0));
  if (!pair) error->all(FLERR, "Fix disph/h requires pair_style disph");
  list_ncalls = -1;    // the support list is rebuilt at the first step of every run
  // a particle alone counts V_D 2^D sigma w(0) neighbors: NNGB must be larger
  const int dim             = domain->dimension;
  const SPHDI::Kernel &kern = pair->kernel();
  const double self =
      SPHDI::unit_ball_volume(dim) * SPHDI::ipow(Kernel::support, dim) * kern.sigma() * kern.w(0.0);
  ngas = group->count(igroup);
  check_gas_types();
  integrator = nullptr;
  for (Fix *f : modify->get_fix_by_style("^disph/kdk$")) {
    auto *kdk = dynamic_cast<FixDISPHKDK *>(f);
    if (kdk && kdk->active_only()) integrator = kdk;
  }
  if (integrator && pair->viscosity().time_dependent())
    error->all(FLERR, "Fix disph/h: a time-dependent viscosity switch is not available with fix "
                      "disph/kdk forces active (alpha would advance with the steps of the others)");
  if (nngb >= ngas)
    error->all(FLERR,
               "Fix disph/h: NNGB = {} is not smaller than the number of particles {} in group {}",
               nngb, ngas, group->names[igroup]);
  if (nngb <= self)
    error->all(FLERR,
               "Fix disph/h: NNGB = {} is not larger than a particle's own contribution {:.4g} "
               "for kernel {} in {}-d",
               nngb, self, Kernel::name(kern.type()), dim);
  nonconverged_run.reset();
  clamped_run.reset();
  illconditioned_run.reset();
  cfl_violations = 0;
  list_seconds = solve_seconds = 0.0;
  limit_growths = immediate_growths = list_builds = list_rows = solves_run = solves_setup = 0;
  iterations_run = iterations_setup = 0.0;
  next_reneighbor                   = -1;
  // the ghost atoms are valid while no atom has moved half the skin since the last
  // reneighboring: LAMMPS must check that before every step (the support list
  // tests itself, list_expired)
  if ((neighbor->every > 1 || neighbor->delay > 0) && comm->me == 0)
    error->warning(FLERR,
                   "Fix disph/h: neigh_modify every {} delay {}: the ghost atoms are renewed "
                   "only when LAMMPS reneighbors, so atoms that move more than half the skin "
                   "between checks lose neighbors; use neigh_modify every 1 delay 0 check yes",
                   neighbor->every, neighbor->delay);
}

/* the gas types are those with a pair disph coefficient: all their atoms must be
   in the group, and the group must hold no other atoms (pair_style hybrid/overlay
   disph ... grav/long with pair_coeff for the gas types only, fix disph/h on their
   group): SPH sums over particles without a gas state would be wrong physics */
void FixDISPHH::check_gas_types()
{
  const int ntypes = atom->ntypes;
  std::vector<bigint> local(2 * (ntypes + 1), 0), count(2 * (ntypes + 1), 0);
  for (int i = 0; i < atom->nlocal; i++) local[2 * atom->type[i] + (is_gas(i) ? 1 : 0)]++;
  MPI_Allreduce(local.data(), count.data(), 2 * (ntypes + 1), MPI_LMP_BIGINT, MPI_SUM, world);
  const char *gname = group->names[igroup];
  for (int t = 1; t <= ntypes; t++) {
    const bigint outside = count[2 * t], inside = count[2 * t + 1];
    if (pair->is_gas_type(t) && outside > 0)
      error->all(
          FLERR,
          "Fix disph/h: type {} has a pair disph coefficient (gamma {}), but {} of its atoms "
          "are not in group {} of fix {}: pair disph acts on the gas of that group only; put "
          "all atoms of type {} in the group, or give type {} no pair disph coefficient "
          "(pair_style hybrid/overlay disph ... grav/long, pair_coeff for the gas types only)",
          t, pair->gamma_of(t), outside, gname, id, t, t);
    if (!pair->is_gas_type(t) && inside > 0)
      error->all(
          FLERR,
          "Fix disph/h: {} atoms of type {} are in group {} of fix {}, but type {} has no pair "
          "disph coefficient: the SPH sums would include particles that are not gas (dark "
          "matter, for example); define fix disph/h for the group of the gas types only",
          inside, t, gname, id, t);
  }
}

/* n_i ~ rho_i / m_i from the data file, or the box mean where rho is not set */
double FixDISPHH::initial_guess(int i, double mean_number_density) const
{
  const double m = atom->rmass_flag ? atom->rmass[i] : atom->mass[atom->type[i]];
  const double n = (atom->rho[i] > 0.0 && m > 0.0) ? atom->rho[i] / m : mean_number_density;
  const int dim  = domain->dimension;
  return 0.5 * std::pow(nngb / (SPHDI::unit_ball_volume(dim) * n), 1.0 / dim);
}

void FixDISPHH::initialise_unset_h()
{
  const int dim = domain->dimension;
  double volume = domain->xprd * domain->yprd;
  if (dim == 3) volume *= domain->zprd;
  const double mean_n = static_cast<double>(ngas) / volume;
  for (int i = 0; i < atom->nlocal; i++)
    if (is_gas(i) && !(h[i] > 0.0)) h[i] = initial_guess(i, mean_n);
}

/* hcap of the start of a run: hmax, or hgrow times the largest h (estimated where
   not yet set); it grows during the run without hmax (grow_limit) */
void FixDISPHH::start_run_limit()
{
  // the communication cutoff of an earlier run's growth goes back to the user's
  // comm_modify value (or 0), unless the user has set another since
  if (comm->cutghostuser != cutghost_set) user_cutghost = comm->cutghostuser;
  comm->cutghostuser = cutghost_set = user_cutghost;
  // (called by pair disph's init, before this fix's own)
  ngas = group->count(igroup);
  // a particle without h starts from the density estimate also with hmax (then at
  // most hmax): the support list of the first solve needs radii > 0
  initialise_unset_h();
  // with NNGB < N a support never needs to exceed a periodic box; a far larger limit
  // only multiplies the ghost atoms (periodic images) without bound. Open
  // (shrink-wrapped) dimensions set no bound: an expanding gas may need more.
  double period       = 0.0;
  const double prd[3] = {domain->xprd, domain->yprd, domain->zprd};
  for (int d = 0; d < domain->dimension; d++)
    if (domain->periodicity[d]) period = std::max(period, prd[d]);
  hperiodic = 2.0 * period / Kernel::support;
  if (hmax_user > 0.0) {
    hcap = hmax_user;
    for (int i = 0; i < atom->nlocal; i++) h[i] = std::min(h[i], hcap);
    if (hperiodic > 0.0 && hcap > hperiodic)
      error->all(FLERR,
                 "Fix disph/h: hmax {} gives a neighbor cutoff {} larger than twice the periodic "
                 "box length {}; lower hmax",
                 hcap, Kernel::support * hcap, period);
  } else {
    double hlocal = 0.0, hglobal = 0.0;
    for (int i = 0; i < atom->nlocal; i++)
      if (is_gas(i)) hlocal = std::max(hlocal, h[i]);
    MPI_Allreduce(&hlocal, &hglobal, 1, MPI_DOUBLE, MPI_MAX, world);
    if (!(hglobal > 0.0))
      error->all(FLERR, "Fix disph/h: cannot estimate the smoothing lengths; set hmax");
    hcap = hgrow * hglobal;
    if (hperiodic > 0.0) hcap = std::min(hcap, hperiodic);
  }
  if (hmin >= hcap)
    error->all(FLERR, "Fix disph/h: hmin {} is not below the smoothing-length limit {}; raise hmax",
               hmin, hcap);
}

double FixDISPHH::neighbor_cutoff() const
{
  return Kernel::support * hcap;
}

/* without hmax the ghost cutoff follows the smoothing lengths; LAMMPS' multi
   communication mode has per-collection cutoffs this fix does not set */
bool FixDISPHH::limit_can_grow() const
{
  return hmax_user == 0.0 && comm->mode == 0;
}

/* a limit hgrow times h_needed (at least 5 % above the present one), and LAMMPS'
   communication cutoff 2 hcap + skin to go with it: the ghost atoms cover it from
   the next exchange of atoms on (the caller makes that happen) */
void FixDISPHH::grow_limit(double h_needed)
{
  if (hperiodic > 0.0 && h_needed > hperiodic)
    error->all(FLERR,
               "Fix disph/h: particles need a smoothing length of about {:.4g} at step {}, a "
               "neighbor cutoff {:.4g} above twice the periodic box length {:.4g}: the periodic "
               "box is too small for NNGB = {}",
               h_needed, update->ntimestep, Kernel::support * h_needed,
               0.5 * Kernel::support * hperiodic, nngb);
  hcap = std::max(hgrow * h_needed, 1.05 * hcap);
  if (hperiodic > 0.0) hcap = std::min(hcap, hperiodic);
  comm->cutghostuser = cutghost_set =
      std::max(user_cutghost, Kernel::support * hcap + neighbor->skin);
  comm->setup();
  limit_growths++;
}

/* the reneighboring of Verlet (exchange, borders, LAMMPS' lists) inside a force
   evaluation, after grow_limit, when a particle needs more than the ghost atoms
   cover: the forces are cleared again for the new ghost atoms. The pre-exchange
   hooks of the fixes are not repeated (they ran if this step reneighbored) */
void FixDISPHH::reneighbor_now()
{
  const int triclinic = domain->triclinic;
  if (triclinic) domain->x2lamda(atom->nlocal);
  domain->pbc();
  if (domain->box_change) domain->reset_box();
  comm->setup();
  if (neighbor->style) neighbor->setup_bins();
  comm->exchange();
  comm->borders();
  if (triclinic) domain->lamda2x(atom->nlocal + atom->nghost);
  if (update->setupflag)
    modify->setup_pre_neighbor();
  else
    modify->pre_neighbor();
  neighbor->build(1);
  const int nall = atom->nlocal + atom->nghost;
  for (int i = 0; i < nall; i++) {
    atom->f[i][0] = atom->f[i][1] = atom->f[i][2] = 0.0;
    atom->desph[i]                                = 0.0;
    if (atom->drho) atom->drho[i] = 0.0;
    if (atom->torque_flag) atom->torque[i][0] = atom->torque[i][1] = atom->torque[i][2] = 0.0;
  }
  immediate_growths++;
}

void FixDISPHH::grow_step_arrays()
{
  const bool grow_all   = atom->nmax > nmax_step;
  const bool grow_local = atom->nlocal > nowned_step;
  if (grow_all) nmax_step = atom->nmax;
  if (grow_local) nowned_step = std::min(atom->nmax, atom->nlocal + atom->nlocal / 8 + 64);
  for (const auto &a : STEP_ARRAYS) {
    if (!(a.ghosts ? grow_all : grow_local)) continue;
    memory->destroy(this->*a.member);
    memory->create(this->*a.member, a.ghosts ? nmax_step : nowned_step, a.name);
  }
}

/* a particle with no positive mass or energy, or a non-finite state, cannot enter
   the SPH sums: stop with its ID */
void FixDISPHH::check_particle_state()
{
  // instantiated twice: for group all the test is compiled out
  auto loops = [&](auto gas) {
    double **x         = atom->x;
    double **v         = atom->v;
    const double *esph = atom->esph;
    for (int i = 0; i < atom->nlocal; i++) {
      if (!gas(i)) continue;
      const double m = pair->mass_of(i);
      if (!(m > 0.0))
        error->one(
            FLERR,
            "Fix disph/h: atom {} has mass {} (must be > 0) at step {} (type {}, gas of group {})",
            atom->tag[i], m, update->ntimestep, atom->type[i], group->names[igroup]);
      if (!std::isfinite(x[i][0] + x[i][1] + x[i][2]) ||
          !std::isfinite(v[i][0] + v[i][1] + v[i][2]))
        error->one(FLERR, "Fix disph/h: atom {} has a non-finite position or velocity at step {}",
                   atom->tag[i], update->ntimestep);
      if (!(esph[i] > 0.0) || !std::isfinite(esph[i]))
        error->one(FLERR,
                   "Fix disph/h: atom {} has internal energy esph = {} (must be finite and > 0) at "
                   "step {} (type {}, gas of group {})",
                   atom->tag[i], esph[i], update->ntimestep, atom->type[i], group->names[igroup]);
    }
  };
  if (all_gas)
    return loops([](int) {
      return true;
    });
  return loops(gas_test());
}

void FixDISPHH::setup_pre_force(int)
{
  // fix sph sets vest = v on owned atoms at setup. A run that continues the saved
  // state unchanged (after read_restart, or a run after a run) uses the saved vest
  // instead, as the earlier run would have on its next step: v holds it until the
  // forces are computed (setup_pre_reverse), so that fix sph, before or after this
  // fix, copies the same value
  grow_owned(atom->nlocal);
  continuing = update->whichflag == 1 && state_unchanged();
  if (continuing && comm->me == 0)
    utils::logmesg(lmp, "Fix disph/h: the run continues the saved state of the last step (its "
                        "velocity estimates and half-step energies enter the first forces)\n");
  double **v    = atom->v;
  double **vest = atom->vest;
  for (int i = 0; i < atom->nlocal; i++) {
    for (int k = 0; k < 3; k++) {
      if (continuing) {
        saved[i][SAVED_V + k] = v[i][k];
        v[i][k]               = saved[i][SAVED_VEST + k];
      }
      vest[i][k] = v[i][k];
    }
    if (continuing) {
      atom->esph[i]               = saved[i][SAVED_EFORCE];
      history[i][HISTORY_D1]      = saved[i][SAVED_D1];
      history[i][HISTORY_D2]      = saved[i][SAVED_D2];
      history[i][HISTORY_SPAN]    = saved[i][SAVED_SPAN];
      history[i][HISTORY_ELAPSED] = saved[i][SAVED_ELAPSED];
    }
  }
  comm_mode = COMM_VEST;
  comm->forward_comm(this, 4);
  compute_sums();
  if (!lattice_checked) {    // once per fix: particles on a perfect lattice stay on it
    lattice_checked = true;
    support_rows_all();
    auto histogram = SPHDI::neighborhood_histogram(atom->x, h, support_list, atom->nlocal,
                                                   Kernel::support, gas_mask(), groupbit);
    MPI_Allreduce(MPI_IN_PLACE, histogram.data(), SPHDI::LATTICE_BUCKETS, MPI_LONG_LONG, MPI_SUM,
                  world);
    const double on_lattice = SPHDI::lattice_fraction(histogram);
    if (on_lattice >= SPHDI::LATTICE_WARN_FRACTION && comm->me == 0)
      error->warning(FLERR, SPHDI::lattice_warning(on_lattice));
  }
}

void FixDISPHH::setup_pre_reverse(int, int)
{
  if (!continuing) return;
  double **v = atom->v;
  for (int i = 0; i < atom->nlocal; i++) {
    for (int k = 0; k < 3; k++) v[i][k] = saved[i][SAVED_V + k];
    atom->esph[i] = saved[i][SAVED_E];
  }
  comm_mode = COMM_VEST;
  comm->forward_comm(this, 4);
  continuing = false;
}

/* the state a restart file written at the end of this step stores */
void FixDISPHH::end_of_step()
{
  if (output->restart_flag && update->ntimestep == output->next_restart) save_state();
}

void FixDISPHH::save_state()
{
  grow_owned(atom->nlocal);
  double **x = atom->x, **v = atom->v, **vest = atom->vest;
  for (int i = 0; i < atom->nlocal; i++) {
    double *row = saved[i];
    domain->unmap(x[i], atom->image[i], row + SAVED_X);
    for (int k = 0; k < 3; k++) {
      row[SAVED_V + k]    = v[i][k];
      row[SAVED_VEST + k] = vest[i][k];
    }
    row[SAVED_E]       = atom->esph[i];
    row[SAVED_D1]      = history[i][HISTORY_D1];
    row[SAVED_D2]      = history[i][HISTORY_D2];
    row[SAVED_SPAN]    = history[i][HISTORY_SPAN];
    row[SAVED_ELAPSED] = history[i][HISTORY_ELAPSED];
    row[SAVED_FLAG]    = 1.0;
  }
}

/* whether every atom still has the saved state: positions (unwrapped, to the
   round-off of a periodic wrap), velocities and energies */
bool FixDISPHH::state_unchanged() const
{
  const double scale = std::max({domain->xprd, domain->yprd, domain->zprd});
  int ok             = 1;
  double **x = atom->x, **v = atom->v;
  for (int i = 0; i < atom->nlocal && ok; i++) {
    const double *row = saved[i];
    if (row[SAVED_FLAG] != 1.0 || row[SAVED_E] != atom->esph[i]) ok = 0;
    double xu[3];
    domain->unmap(x[i], atom->image[i], xu);
    for (int k = 0; k < 3 && ok; k++)
      if (std::fabs(xu[k] - row[SAVED_X + k]) > 1.0e-12 * scale || v[i][k] != row[SAVED_V + k])
        ok = 0;
  }
  int all_ok;
  MPI_Allreduce(&ok, &all_ok, 1, MPI_INT, MPI_MIN, world);
  return all_ok == 1;
}

void FixDISPHH::pre_force(int)
{
  compute_sums();
}

void FixDISPHH::min_pre_force(int)
{
  compute_sums();
}

/* the per-atom weights x_j and xt_j of the sums and the sound speeds, for owned
   and ghost atoms (the ghosts' esph is current: atom_style sph forwards it every
   step) */
void FixDISPHH::compute_weights(int nall)
{
  // instantiated twice: for group all the test is compiled out
  const int nthreads = comm->nthreads;
  auto loops         = [&](auto gas) {
    const SPHDI::Scheme &scheme = pair->scheme();
    const double *esph          = atom->esph;
    const int *type             = atom->type;
#if defined(_OPENMP)
#  pragma omp parallel for schedule(static) num_threads(nthreads) if (nthreads > 1)
#endif
    for (int j = 0; j < nall; j++) {
      if (!gas(j)) {
        x_weight[j] = xt_weight[j] = sound_speed[j] = 0.0;
        continue;
      }
      const double m = pair->mass_of(j);
      const double g = pair->gamma_of(type[j]);
      x_weight[j]    = scheme.volume_weight(m, esph[j], g);
      xt_weight[j]   = scheme.constraint_weight(m);
      sound_speed[j] = pair->units().sound_speed(g, esph[j] / m);
    }
  };
  if (all_gas)
    return loops([](int) {
      return true;
    });
  return loops(gas_test());
}

/* the threads of the solve, the sums and the list build: comm->nthreads (package omp
   N or OMP_NUM_THREADS), at most one per particle */
int FixDISPHH::solve_threads(int nlocal) const
{
  if (!SPHDI::threads_available()) return 1;
  return std::max(1, std::min(comm->nthreads, nlocal));
}

void FixDISPHH::build_list(int nlocal, int nall)
{
  const double start = MPI_Wtime();
  // the grids are binned at the support radii: a radius of 0 would give cells of
  // size 0 (every h is estimated before the first build; this guards that)
  for (int i = 0; i < nlocal; i++)
    if (is_gas(i) && !(h[i] > 0.0))
      error->one(FLERR,
                 "Fix disph/h: atom {} has smoothing length {} before the neighbor list is "
                 "built at step {} (set hmin, or h in the data file)",
                 atom->tag[i], h[i], update->ntimestep);
  std::vector<double> list_radius(nall);
  for (int j = 0; j < nall; j++) list_radius[j] = Kernel::support * h[j] * (1.0 + list_margin);
  // forces active: the grids of the epoch only, the rows when they are asked for
  // (support_rows); otherwise every row now
  if (integrator && !all_rows)
    support_list.bin(atom->x, list_radius.data(), nlocal, nall, domain->dimension, neighbor->skin,
                     gas_mask(), groupbit, solve_threads(nlocal));
  else
    support_list.build(atom->x, list_radius.data(), nlocal, nall, domain->dimension, neighbor->skin,
                       gas_mask(), groupbit, solve_threads(nlocal));
  list_builds++;
  list_rows += support_list.rows();
  list_seconds += MPI_Wtime() - start;
}

/* the rows of owned atoms [atoms, atoms + n) that the list has not searched in this
   epoch, from its grids of the epoch (sphdi_neighbors.h): the same rows as a build of
   all at the epoch. Without forces active every row is there already */
void FixDISPHH::support_rows(const int *atoms, int n)
{
  const double start     = MPI_Wtime();
  const long long before = support_list.rows();
  support_list.build_rows(atoms, n, solve_threads(atom->nlocal));
  list_rows += support_list.rows() - before;
  list_seconds += MPI_Wtime() - start;
}

void FixDISPHH::support_rows_all()
{
  row_atoms.clear();
  for (int i = 0; i < atom->nlocal; i++)
    if (!support_list.has_row(i)) row_atoms.push_back(i);
  support_rows(row_atoms.data(), static_cast<int>(row_atoms.size()));
}

/* forces active: the rows of the gas particles solved now (the active ones) */
void FixDISPHH::build_active_rows(int nlocal)
{
  const GasTest gas = gas_test();
  row_atoms.clear();
  for (int i = 0; i < nlocal; i++)
    if (gas(i) && integrator->is_active(i) && !support_list.has_row(i)) row_atoms.push_back(i);
  support_rows(row_atoms.data(), static_cast<int>(row_atoms.size()));
}

/* the radius within which the support list holds every neighbor of owned atom i
   now (sphdi_neighbors.h), with the largest displacement of any atom since the build */
double FixDISPHH::list_complete_radius(int i, double max_displacement) const
{
  return support_list.complete_radius(i, support_list.displacement(i, atom->x), max_displacement);
}

/* whether the list may miss a pair at the supports 2h the solve starts from (the
   largest displacement since the build, D, returned in max_displacement): the list
   is kept while 2h_k - R_k + |d_k| + D <= skin for every atom k (sphdi_neighbors.h).
   One reduction of two maxima */
bool FixDISPHH::list_expired(int nlocal, double &max_displacement) const
{
  const GasTest gas  = gas_test();
  const int nthreads = solve_threads(nlocal);
  double dmax = 0.0, excess = -1.0e300;    // D, max_k 2h_k - R_k + |d_k| (maxima: exact)
#if defined(_OPENMP)
#  pragma omp parallel for schedule(static) num_threads(nthreads) if (nthreads > 1) \
      reduction(max : dmax, excess)
#endif
  for (int i = 0; i < nlocal; i++) {
    if (!gas(i)) continue;
    const double d = support_list.displacement(i, atom->x);
    dmax           = std::max(dmax, d);
    excess         = std::max(excess, Kernel::support * h[i] - support_list.built_radius(i) + d);
  }
  double local[2] = {dmax, excess}, global[2];
  MPI_Allreduce(local, global, 2, MPI_DOUBLE, MPI_MAX, world);
  max_displacement = global[0];
  return global[1] + global[0] > support_list.skin();
}

/* the candidates of one particle from the support list: its entries closer than
   a radius (the list holds every pair within max(R_i, R_j) + skin of the build) */
class FixDISPHH::ListCandidates final : public SPHDI::CandidateSource {
 public:
  ListCandidates(const SPHDI::SupportNeighborList &list, double **x, const double *xt) :
      list_(list), x_(x), xt_(xt)
  {
  }
  void select(int i) { i_ = i; }
  void gather(double radius, SPHDI::Candidates &out) override
  {
    const int *jlist = list_.neighbors(i_);
    const int jnum   = list_.count(i_);
    out.reserve(jnum);
    const double *x0 = x_[0];    // atom->x is one contiguous block
    const double xi = x0[3 * i_], yi = x0[3 * i_ + 1], zi = x0[3 * i_ + 2];
    const double radius_sq = radius * radius;
    int *index             = out.index.data();
    double *r              = out.r.data();
    // every entry is written, the end advanced only for a candidate: no branch to
    // mispredict on the entries outside the radius; the distances and weights of
    // the candidates after, in a loop that vectorises
    int ncand = 0;
    for (int jj = 0; jj < jnum; jj++) {
      const int j     = jlist[jj];
      const double dx = xi - x0[3 * j], dy = yi - x0[3 * j + 1], dz = zi - x0[3 * j + 2];
      const double rsq = dx * dx + dy * dy + dz * dz;
      index[ncand]     = j;
      r[ncand]         = rsq;
      ncand += rsq < radius_sq;
    }
    double *xt = out.xt.data();
#pragma omp simd
    for (int k = 0; k < ncand; k++) {
      r[k]  = std::sqrt(r[k]);
      xt[k] = xt_[index[k]];
    }
    out.count  = ncand;
    out.radius = radius;
  }

 private:
  const SPHDI::SupportNeighborList &list_;
  double **x_;
  const double *xt_;
  int i_ = 0;
};

/* h_i and the sums at it (sphdi_density.h) from the candidates within the list
   radius of i; a support that grows past it gathers them up to the cap, and one
   that grows past the radius the list is complete within has the list rebuilt and
   i solved again; then the velocity terms where they are needed and
   the rate of h along the flow the next step's solve starts from */
SPHDI::SmoothingSolution FixDISPHH::solve_h(int i, const SolvePass &pass, ListCandidates &source,
                                            SPHDI::Candidates &candidates)
{
  const Kernel &kern = pair->kernel();
  source.select(i);
  // within the radius of the build (which the support rarely outgrows: the fewest
  // candidates), or less where the list is complete only within less
  const double complete = list_complete_radius(i, pass.max_displacement);
  source.gather(std::min({support_list.built_radius(i), complete, Kernel::support * hcap}),
                candidates);
  const SPHDI::SmoothingSolution s = SPHDI::solve_smoothing_length(
      kern, pass.target, h[i], x_weight[i], xt_weight[i], source, candidates, pass.weights);
  h[i]              = s.h;
  number_density[i] = s.sums.number_density;
  yt[i]             = s.sums.yt;
  y[i]              = s.sums.y;
  grad_h_factor[i]  = s.sums.grad_h_factor;
  neighbors[i]      = s.sums.neighbors;
  atom->rho[i]      = pair->scheme().mass_density(y[i], pair->mass_of(i), atom->esph[i],
                                                  pair->gamma_of(atom->type[i]));

  double dyt_dt = 0.0;    // d yt_i/dt at fixed h
  if (pass.velocity_needed) {
    const bool tc92 = kern.tc92();
    // div v and curl v for the Balsara factor and the time-dependent alpha
    const bool with_switch = pair->viscosity().uses_balsara() || pair->viscosity().time_dependent();
    SPHDI::with_kernel_type(kern.type(), [&](auto kernel_type) {
      constexpr SPHDI::KernelType T = decltype(kernel_type)::value;
      if (with_switch)
        dyt_dt = tc92 ? velocity_terms<T, true, true>(i, candidates)
                      : velocity_terms<T, false, true>(i, candidates);
      else
        dyt_dt = tc92 ? velocity_terms<T, true, false>(i, candidates)
                      : velocity_terms<T, false, false>(i, candidates);
    });
  } else {
    divv[i] = curlv[i] = signal_velocity[i] = 0.0;
    balsara[i]                              = 1.0;
  }
  // the history takes them once the step's solves are final (advance_history)
  rate_now[i] = predict ? SPHDI::flow_rate_of_log_h(s, nngb, dyt_dt) : 0.0;
  // (the Newton step where the residual is a tenth of the tolerance or more)
  history[i][HISTORY_NEWTON] =
      predict ? SPHDI::log_h_newton_step(s, NEWTON_STEP_RESIDUAL * tol * nngb) : 0.0;
  return s;
}

/* div v, |curl v| (for the Balsara switch, SWITCH) and the signal velocity (for fix
   disph/dt) of particle i at its final h, only where they are needed; returns
   d yt_i/dt at fixed h (with the kernel's own derivative; only with predict).
   One branch-free pass over the candidates (those beyond the support and i itself
   masked out), vectorised with the sums reduced in lanes */
template <SPHDI::KernelType T, bool TC92, bool SWITCH>
double FixDISPHH::velocity_terms(int i, SPHDI::Candidates &cand)
{
  const SPHDI::Viscosity &visc = pair->viscosity();
  const bool need_balsara      = visc.uses_balsara();
  const bool need_vsig = want_signal_velocity != 0 || visc.evolution == SPHDI::AlphaEvolution::CD10;
  const double beta    = pair->viscosity().beta;
  const double *x0     = atom->x[0];    // atom->x and vest are contiguous blocks
  const double *v0     = atom->vest[0];
  const double *cs = sound_speed, *xtw = xt_weight;
  const double hh    = h[i];
  const double hinv  = 1.0 / hh;
  const double gnorm = pair->kernel().sigma() * SPHDI::ipow(hinv, domain->dimension + 1);
  // comoving run: physical sound speeds and the Hubble flow in the signal velocity
  const SPHDI::ComovingFactors &cf = pair->comoving();
  const double cscale = cf.sound_scale, hubble = cf.hubble_flow;
  const double ci = cscale * sound_speed[i];
  const double xi = x0[3 * i], yi = x0[3 * i + 1], zi = x0[3 * i + 2];
  const double vxi = v0[3 * i], vyi = v0[3 * i + 1], vzi = v0[3 * i + 2];
  const int *cj    = cand.index.data();
  const double *cr = cand.r.data();
  double div = 0.0, cx = 0.0, cy = 0.0, cz = 0.0, dyt = 0.0;
  const int nc = cand.count;
  // the pair signal velocities into the candidates' scratch, their maximum after (a
  // maximum reduced in lanes would not vectorise with every instruction set)
  double *pair_vsig = cand.work.data();
#pragma omp simd reduction(+ : div, cx, cy, cz, dyt)
  for (int k = 0; k < nc; k++) {
    const double r  = cr[k];
    const double s  = r * hinv;
    const bool in   = (s < Kernel::support) & (r != 0.0);    // (no branch)
    const int j     = cj[k];
    const double dx = xi - x0[3 * j], dy = yi - x0[3 * j + 1], dz = zi - x0[3 * j + 2];
    const double dvx = vxi - v0[3 * j], dvy = vyi - v0[3 * j + 1], dvz = vzi - v0[3 * j + 2];
    const double dvdr = dvx * dx + dvy * dy + dvz * dz;
    const double rinv = 1.0 / (in ? r : 1.0);
    const double xtj  = xtw[j];    // (loaded unconditionally: a masked load would branch)
    const double vs =
        SPHDI::signal_velocity(ci, cscale * cs[j], beta, (dvdr + hubble * r * r) * rinv);
    // masked by a factor, not a choice: a choice would move the load of c_j into a
    // branch, which does not vectorise (vsig >= 2 c_i >= 0 already)
    const double mask = in ? 1.0 : 0.0;
    pair_vsig[k]      = mask * vs;
    // the prediction of h: the time derivative of yt, with the kernel's own dW/dr
    double wk, dwk;
    SPHDI::Shape<T>::w_dw(s, wk, dwk);
    dyt += in ? xtj * dwk * rinv * dvdr : 0.0;
    if constexpr (SWITCH) {
      // xt_j dW/dr / r, with the gradient of the pair style
      const double g = in ? xtj * gnorm * SPHDI::gradient_shape_select<T, TC92>(s) * rinv : 0.0;
      div += g * dvdr;
      cx += g * (dvy * dz - dvz * dy);
      cy += g * (dvz * dx - dvx * dz);
      cz += g * (dvx * dy - dvy * dx);
    }
  }
  double vsig = 2.0 * ci;
  for (int k = 0; k < nc; k++) vsig = std::max(vsig, pair_vsig[k]);
  divv[i]            = -div / yt[i];
  curlv[i]           = std::sqrt(cx * cx + cy * cy + cz * cz) / yt[i];
  balsara[i]         = need_balsara ? SPHDI::balsara_switch(divv[i], curlv[i], ci, hh) : 1.0;
  signal_velocity[i] = need_vsig ? vsig : 0.0;
  return predict ? gnorm * dyt : 0.0;
}

/* atoms outside the group have no SPH state: zero sums, no signal velocity (fix
   disph/dt and fix disph/cosmo take the time step from the gas), switch 1 */
void FixDISPHH::clear_non_gas(int nlocal)
{
  for (int i = 0; i < nlocal; i++) {
    if (is_gas(i)) continue;
    y[i] = yt[i] = number_density[i] = grad_h_factor[i] = 0.0;
    divv[i] = curlv[i] = signal_velocity[i] = neighbors[i] = 0.0;
    balsara[i]                                             = 1.0;
  }
}

/* the per-particle alpha of a time-dependent viscosity switch (the update rule is
   SPHDI::Viscosity::advance), once per force evaluation after the solves, at the
   end-of-step div v, curl v and signal velocity: a particle without alpha gets its
   initial value; a setup or a minimisation only keeps the div v the next step's
   d(div v)/dt starts from (a run that continues the saved state recomputes the
   div v of its last step, so it continues the switch unchanged). In a comoving
   run the switch sees the physical flow (SPHDI::ComovingFactors: the Hubble flow
   in div v, physical h and c; the signal velocity is physical already) and the
   step dt is cosmic time, so alpha_i evolves as in a static box of the same
   physical gas; divv_prev keeps the physical div v. */
void FixDISPHH::advance_alpha(int nlocal, bool in_setup)
{
  const SPHDI::Viscosity &visc     = pair->viscosity();
  const SPHDI::ComovingFactors &cf = pair->comoving();
  const int dimension              = domain->dimension;
  const GasTest gas                = gas_test();
  const double dt                  = update->dt;
  for (int i = 0; i < nlocal; i++) {
    if (!gas(i)) continue;
    const double div = cf.physical_divergence(divv[i], dimension);
    if (alpha[i] == ALPHA_UNSET)    // new: no div v of a step before (cd10) yet
      alpha[i] = visc.initial_alpha();
    else if (!in_setup) {
      const double ddivv_dt = (div - divv_prev[i]) / dt;
      alpha[i]              = visc.advance(alpha[i], div, cf.physical_curl(curlv[i]), ddivv_dt,
                                           cf.physical_sound_speed(sound_speed[i]), signal_velocity[i],
                                           cf.physical_length(h[i]), dt);
    }
    divv_prev[i] = div;
  }
}

int FixDISPHH::sums_per_atom() const
{
  const SPHDI::Viscosity &visc = pair->viscosity();
  return 3 + (visc.uses_balsara() ? 1 : 0) + (visc.time_dependent() ? 1 : 0);
}

/* the history of the rate of h after this step's solves (one update per step,
   whatever the passes of the solve): the particles solved now add their new rate.
   The setup of a run starts it again (the rate alone), unless the run continues
   the saved state, whose history setup_pre_force restored, and so does a
   minimisation */
void FixDISPHH::advance_history(int nlocal, bool in_setup)
{
  const GasTest gas = gas_test();
  for (int i = 0; i < nlocal; i++) {
    if (!gas(i) || (integrator && !integrator->is_active(i))) continue;
    double *hist = history[i];
    if (in_setup) {
      if (!continuing) hist[HISTORY_D1] = hist[HISTORY_D2] = hist[HISTORY_SPAN] = 0.0;
      dlnh_dt[i] = rate_now[i];
    } else if (hist[HISTORY_ELAPSED] > 0.0) {
      SPHDI::RateHistory r = rate_history(i);
      r.advance(rate_now[i], hist[HISTORY_ELAPSED]);
      dlnh_dt[i]         = r.rate;
      hist[HISTORY_D1]   = r.d1;
      hist[HISTORY_D2]   = r.d2;
      hist[HISTORY_SPAN] = r.span;
    } else
      dlnh_dt[i] = rate_now[i];
    hist[HISTORY_ELAPSED] = 0.0;
  }
}

/* the starting point of this step's solve: h moved along the flow by the integral
   over the step of the quadratic through the rates d ln h/dt of the particle's
   last three solves (SPHDI::RateHistory: third order in the steps; over the
   sub-steps of a particle that is not solved, on along the same quadratic), the
   first step after a solve from the root its Newton step points to, so that a
   particle in a compression or expansion starts near its solution (the
   linearised constraint: h^D yt stays constant, d ln h/dt ~ (div v)/D). Only a
   starting point: the solve converges to the same tolerance from it. The change
   is bounded by the margin of the neighbor list (a larger one would gather up to
   the cap). */
void FixDISPHH::predict_h(int nlocal)
{
  const double dt    = update->dt;
  const double bound = std::log1p(list_margin);
  const GasTest gas  = gas_test();
  const int nthreads = solve_threads(nlocal);
#if defined(_OPENMP)
#  pragma omp parallel for schedule(static) num_threads(nthreads) if (nthreads > 1)
#endif
  for (int i = 0; i < nlocal; i++)
    if (gas(i) && h[i] > 0.0) {
      double *hist = history[i];
      h[i] = SPHDI::predicted_h(h[i], rate_history(i), hist[HISTORY_NEWTON], hist[HISTORY_ELAPSED],
                                dt, bound);
      hist[HISTORY_ELAPSED] += dt;
    }
}

void FixDISPHH::compute_sums()
{
  const GasTest gas = gas_test();
  grow_owned(atom->nlocal);
  check_particle_state();
  SolvePass settings;
  settings.velocity_needed = predict || want_signal_velocity || pair->viscosity().uses_balsara() ||
                             pair->viscosity().time_dependent();
  // the setup of a run starts from the h it is given (a run that continues the
  // saved state then repeats its last solve), a minimisation moves no particle
  // along v
  settings.in_setup = update->setupflag || update->whichflag != 1;
  if (predict && !settings.in_setup) predict_h(atom->nlocal);
  // what the step's checks need, reduced over the ranks in one MAX and one SUM
  // per pass (each reduction is a synchronisation of all ranks)
  enum { OUTGROWN, H_NEEDED, HMAX, KAPPA, MINUS_COURANT, NMAX };
  enum { CAPPED, NONCONVERGED, ITERATIONS, ILLCONDITIONED, NSUM };
  double max_of[NMAX];
  bigint sum_of[NSUM];
  int nlocal          = 0;
  const int dimension = domain->dimension;
  for (int growth = 0;; growth++) {
    grow_step_arrays();
    grow_owned(atom->nlocal);    // (a reneighboring of the last pass may have brought atoms)
    nlocal         = atom->nlocal;
    const int nall = nlocal + atom->nghost;
    compute_weights(nall);

    // LAMMPS reneighbored (new atom indices, new ghosts), or the particles moved or
    // their supports grew so far that the list may miss a pair (list_expired, with
    // the starting h of this solve): give the ghosts their h, rebuild the list
    bool rebuild = neighbor->ncalls != list_ncalls;
    if (!rebuild) rebuild = list_expired(nlocal, settings.max_displacement);
    if (rebuild) {
      comm_mode = COMM_H;
      comm->forward_comm(this, 1);
      list_ncalls = neighbor->ncalls;
    }
    bigint iterations = 0;
    for (int pass = 0;; pass++) {
      if (rebuild) {
        build_list(nlocal, nall);
        settings.max_displacement = 0.0;
      }
      if (integrator) build_active_rows(nlocal);
      const double solve_start = MPI_Wtime();
      bigint local_sum[NSUM]   = {0, 0, 0, 0};
      double local_max[NMAX]   = {0.0, 0.0, 0.0, 0.0, -1.0e300};
      settings.target          = {nngb, tol, hmin, hcap, maxiter};
      settings.weights         = {x_weight, xt_weight};
      // the particles in small blocks that the threads take one at a time (a thread
      // with less of a core takes fewer); each solve is the particle's own, and the
      // counts are integers and maxima, so nothing depends on the number of threads
      const int nthreads = solve_threads(nlocal);
      if (static_cast<int>(thread_candidates.size()) < nthreads) thread_candidates.resize(nthreads);
      std::vector<bigint> chunk_sum(NSUM * nthreads, 0);
      std::vector<double> chunk_max(NMAX * nthreads, 0.0);
#if defined(_OPENMP)
#  pragma omp parallel num_threads(nthreads) if (nthreads > 1)
#endif
      {
        const int c = SPHDI::thread_index();
        ListCandidates source(support_list, atom->x, xt_weight);
        bigint *csum = &chunk_sum[NSUM * c];
        double *cmax = &chunk_max[NMAX * c];
#if defined(_OPENMP)
#  pragma omp for schedule(dynamic, SOLVE_BLOCK)
#endif
        for (int i = 0; i < nlocal; i++) {
          if (!gas(i)) continue;
          // an inactive particle keeps the sums of its last solve and the h predicted
          // along the flow; its y and number density are predicted with that h (the
          // constraint: h^D n stays constant), as GADGET and SWIFT predict the
          // density of their inactive particles: kept at the h of the solve, they
          // would lag a compression or an expansion by up to a whole step
          if (integrator && !integrator->is_active(i)) {
            const double *kept    = integrator->kept_sums(i);
            const double compress = SPHDI::ipow(kept[6] / h[i], dimension);
            y[i]                  = kept[0] * compress;
            grad_h_factor[i]      = kept[1];
            balsara[i]            = kept[2];
            number_density[i]     = kept[3] * compress;
            signal_velocity[i]    = kept[4];
            dlnh_dt[i]            = kept[5];
            atom->rho[i] = pair->scheme().mass_density(y[i], pair->mass_of(i), atom->esph[i],
                                                       pair->gamma_of(atom->type[i]));
            continue;
          }
          const SPHDI::SmoothingSolution s = solve_h(i, settings, source, thread_candidates[c]);
          csum[ITERATIONS] += s.evaluations;
          if (s.status == SPHDI::SmoothingStatus::CAP) {
            csum[CAPPED]++;
            cmax[H_NEEDED] = std::max(cmax[H_NEEDED], s.h_needed);
          } else if (s.status == SPHDI::SmoothingStatus::NOT_CONVERGED)
            csum[NONCONVERGED]++;
          if (Kernel::support * h[i] > list_complete_radius(i, settings.max_displacement))
            cmax[OUTGROWN] = 1.0;
          cmax[HMAX] = std::max(cmax[HMAX], h[i]);
        }
      }
      for (int c = 0; c < nthreads; c++) {
        for (int k = 0; k < NSUM; k++) local_sum[k] += chunk_sum[NSUM * c + k];
        for (int k : {OUTGROWN, H_NEEDED, HMAX})
          local_max[k] = std::max(local_max[k], chunk_max[NMAX * c + k]);
      }
      iterations += local_sum[ITERATIONS];
      local_sum[ITERATIONS] = iterations;
      local_conditioning(nlocal, local_max[KAPPA], local_sum[ILLCONDITIONED]);
      if (cflcheck > 0.0) local_max[MINUS_COURANT] = -local_courant_limit(nlocal);
      solve_seconds += MPI_Wtime() - solve_start;
      MPI_Allreduce(local_max, max_of, NMAX, MPI_DOUBLE, MPI_MAX, world);
      MPI_Allreduce(local_sum, sum_of, NSUM, MPI_LMP_BIGINT, MPI_SUM, world);
      // a support that grew past the radius the list is complete within may have
      // missed neighbors: send the new h to the ghosts, rebuild with it, solve again
      if (max_of[OUTGROWN] == 0.0) break;
      if (pass + 1 >= MAX_LIST_PASSES)
        error->all(FLERR,
                   "Fix disph/h: smoothing lengths kept growing past the neighbor-list margin "
                   "after {} rebuilds at step {}",
                   MAX_LIST_PASSES, update->ntimestep);
      comm_mode = COMM_H;
      comm->forward_comm(this, 1);
      rebuild = true;
    }
    // a particle needs more than the ghost atoms cover (at the setup of a run, or
    // a support that grew faster than the growth ahead of time below allowed):
    // grow the cutoff, reneighbor now and solve this step again
    if (sum_of[CAPPED] == 0 || !limit_can_grow()) break;
    if (growth + 1 >= MAX_GROWTHS)
      error->all(FLERR,
                 "Fix disph/h: the smoothing-length limit grew {} times at step {} and "
                 "particles still need more (now {:.6g}, the largest needed about {:.4g})",
                 MAX_GROWTHS, update->ntimestep, hcap, max_of[H_NEEDED]);
    grow_limit(max_of[H_NEEDED]);
    reneighbor_now();
  }
  advance_history(nlocal, settings.in_setup);
  hmax_now = max_of[HMAX];
  // the ghost cutoff grows at the next step's exchange of atoms when the largest
  // h has less than sqrt(hgrow) of room left (h changes little in one step)
  if (limit_can_grow() && hmax_now * std::sqrt(hgrow) > hcap)
    next_reneighbor = update->ntimestep + 1;

  const bigint capped = sum_of[CAPPED], nonconverged = sum_of[NONCONVERGED];
  clamped_now = capped;
  if (capped > 0) {
    if (!overflow_clamp) overflow_error(capped, max_of[H_NEEDED]);
    count_in_run(clamped_run, capped, [&] {
      return fmt::format("Fix disph/h: {} particles need a smoothing length above the limit {:.6g} "
                         "at step {} (the largest about {:.4g}): held at the limit with the "
                         "neighbors they have (overflow clamp)",
                         capped, hcap, update->ntimestep, max_of[H_NEEDED]);
    });
  }
  if (!all_gas) clear_non_gas(nlocal);
  for (int i = 0; i < nlocal; i++)
    if (gas(i) && (!std::isfinite(y[i] + grad_h_factor[i]) || !(y[i] > 0.0)))
      error->one(FLERR,
                 "Fix disph/h: atom {} has non-finite SPH sums (y = {}, grad-h factor = {}) "
                 "at step {}",
                 atom->tag[i], y[i], grad_h_factor[i], update->ntimestep);

  if (nonconverged > maxfail * ngas)
    error->all(FLERR,
               "Fix disph/h: {} of {} smoothing-length solves did not converge within maxiter = "
               "{} at step {} (more than maxfail = {} of them)",
               nonconverged, ngas, maxiter, update->ntimestep, maxfail);
  count_in_run(nonconverged_run, nonconverged, [&] {
    return fmt::format("Fix disph/h: {} particles did not converge within maxiter = {} at step {}",
                       nonconverged, maxiter, update->ntimestep);
  });
  mean_iterations = ngas > 0 ? static_cast<double>(sum_of[ITERATIONS]) / ngas : 0.0;
  iterations_run += mean_iterations;
  solves_run++;
  if (update->setupflag) {
    iterations_setup += mean_iterations;
    solves_setup++;
  }
  if (cflcheck > 0.0) check_time_step(-max_of[MINUS_COURANT]);
  check_conditioning(max_of[KAPPA], sum_of[ILLCONDITIONED]);

  if (pair->viscosity().time_dependent()) advance_alpha(nlocal, settings.in_setup);
  for (int i = 0; integrator && i < nlocal; i++) {
    double *kept = integrator->kept_sums(i);
    kept[0]      = y[i];
    kept[1]      = grad_h_factor[i];
    kept[2]      = balsara[i];
    kept[3]      = number_density[i];
    kept[4]      = signal_velocity[i];
    kept[5]      = dlnh_dt[i];
    kept[6]      = h[i];
  }
  comm_mode = COMM_SUMS;
  comm->forward_comm(this, sums_per_atom());
  for (int i = 0; i < nlocal; i++) saved[i][SAVED_EFORCE] = atom->esph[i];
}

/* n occurrences of a condition in this run: the first one prints the warning
   first_warning() returns (formatted on rank 0 only), post_run prints the total */
template <typename Message>
void FixDISPHH::count_in_run(RunCount &count, bigint n, Message first_warning)
{
  if (n <= 0) return;
  if (!count.warned && comm->me == 0)
    error->warning(FLERR,
                   first_warning() +
                       " (further occurrences counted, total reported at the end of the run)");
  count.warned = true;
  count.total += n;
}

/* the error of overflow error: how many particles need more than hcap, and the
   hmax that would hold the largest h estimated (h_needed, from N ~ h^D,
   which underestimates at a free surface: 5 % margin, rounded up) */
void FixDISPHH::overflow_error(bigint count, double h_needed)
{
  const double margin      = 1.05;
  const double digits      = std::pow(10.0, std::floor(std::log10(margin * h_needed)) - 2.0);
  const double hmax_needed = std::ceil(margin * h_needed / digits) * digits;
  if (hmax_user == 0.0)    // the limit cannot grow: comm_modify mode multi
    error->all(
        FLERR,
        "Fix disph/h: {} particles need a smoothing length above the limit {:.6g} at step {} "
        "(the largest about {:.4g}), and with comm_modify mode multi the ghost cutoff "
        "cannot grow; give hmax >= {:.3g}, or overflow clamp",
        count, hcap, update->ntimestep, h_needed, hmax_needed);
  error->all(FLERR,
             "Fix disph/h: {} particles need a smoothing length above the limit {:.6g} at step {} "
             "(the largest about {:.4g}); give hmax >= {:.3g}, or overflow clamp",
             count, hcap, update->ntimestep, h_needed, hmax_needed);
}

/* kappa_i = 1/(n_i dV_i) = y_i/(n_i x_i), the particles per volume element against
   the number density: 1 for equal-mass SSPH. DISPH's dV = x/y collapses where a
   cold particle's smoothed pressure comes from hot neighbors (kappa of 1e4-1e7
   at a blast wave, doc/stability.md): warned when above kappamax */
void FixDISPHH::local_conditioning(int nlocal, double &kappa_max, bigint &above) const
{
  const GasTest gas = gas_test();
  for (int i = 0; i < nlocal; i++) {
    if (!gas(i)) continue;
    const double kappa = y[i] / (number_density[i] * x_weight[i]);
    kappa_max          = std::max(kappa_max, kappa);
    if (kappa > kappamax) above++;
  }
}

void FixDISPHH::check_conditioning(double kappa_max, bigint above)
{
  kappa_now = kappa_max;
  // only the DISPH volume element is ill-conditioned this way (SSPH's is m/rho)
  if (pair->scheme().formulation != SPHDI::Formulation::DISPH) return;
  count_in_run(illconditioned_run, above, [&] {
    return fmt::format("Fix disph/h: {} particles have a DISPH volume element with 1/(n dV) up "
                       "to {:.3g} > kappamax = {} at step {} (cold particles next to hot ones); "
                       "use pair_style disph disph exponent auto 100 (or exponent 0.1, or ssph)",
                       above, kappa_now, kappamax, update->ntimestep);
  });
}

/* dt against the Courant limit min_i 2h_i / v_sig,i (v_sig = 2 c_i unless fix
   disph/dt has the signal velocities computed): warn, once per run, when dt exceeds
   cflcheck times it; later steps are counted and reported at the end of the run */
double FixDISPHH::local_courant_limit(int nlocal, double courant_number) const
{
  double limit       = NO_COURANT_LIMIT;
  const int nthreads = solve_threads(nlocal);
#if defined(_OPENMP)
#  pragma omp parallel for schedule(static) num_threads(nthreads) if (nthreads > 1) \
      reduction(min : limit)
#endif
  for (int i = 0; i < nlocal; i++) limit = std::min(limit, courant_limit(i, courant_number));
  return limit;
}

/* comoving run: the physical support a 2h over the physical signal velocity
   (estimated with 2 a^(-3(gamma-1)/2) c without the signal velocities) */
double FixDISPHH::courant_limit(int i, double courant_number) const
{
  const double vsig = want_signal_velocity ? signal_velocity[i] : 2.0 * sound_speed[i];
  if (!(vsig > 0.0)) return NO_COURANT_LIMIT;
  const double limit               = courant_number * Kernel::support * h[i] / vsig;
  const SPHDI::ComovingFactors &cf = pair->comoving();
  if (!cf.active) return limit;
  return limit * (want_signal_velocity ? cf.length_scale : cf.length_scale / cf.sound_scale);
}

void FixDISPHH::check_time_step(double global_limit)
{
  // at setup fix disph/dt has not yet replaced the timestep placeholder
  if (update->setupflag && want_signal_velocity) return;
  if (update->dt <= cflcheck * global_limit) return;
  if (cfl_violations == 0 && comm->me == 0)
    error->warning(FLERR,
                   "Fix disph/h: the time step {} is {:.3g} times the Courant limit {:.4g} = "
                   "min 2h/v_sig at step {} (cflcheck {}; further steps counted)",
                   update->dt, update->dt / global_limit, global_limit, update->ntimestep,
                   cflcheck);
  cfl_violations++;
}

/* the statistics of the package's own neighbor list for the run (LAMMPS' own
   "Total # of neighbors" counts its lists, which this package does not use) */
void FixDISPHH::post_run()
{
  save_state();
  // the entries per row searched (every gas particle's, without forces active)
  double local[4] = {static_cast<double>(support_list.size()),
                     static_cast<double>(interacting_pairs),
                     static_cast<double>(support_list.rows()), static_cast<double>(list_rows)};
  double total[4];
  MPI_Allreduce(local, total, 4, MPI_DOUBLE, MPI_SUM, world);
  bigint builds;    // per rank: the list is rebuilt on every rank together
  MPI_Allreduce(&list_builds, &builds, 1, MPI_LMP_BIGINT, MPI_MAX, world);
  if (comm->me == 0 && ngas > 0)
    utils::logmesg(lmp,
                   "Fix disph/h: {:.4g} neighbor-list entries and {:.4g} interacting pairs per "
                   "particle (last force evaluation), {} list builds, {:.4g} h iterations per "
                   "particle and solve in {} solves ({:.4g} in the {} solves of its steps, "
                   "the set-up's left out), {:.0f} list rows searched; ghost cutoff 2 hcap = "
                   "{:.6g} (grown {} times in this run, {} of them within a step)\n",
                   total[2] > 0.0 ? total[0] / total[2] : 0.0, total[1] / ngas, builds,
                   solves_run > 0 ? iterations_run / solves_run : 0.0, solves_run,
                   solves_run > solves_setup
                       ? (iterations_run - iterations_setup) / (solves_run - solves_setup)
                       : 0.0,
                   solves_run - solves_setup, total[3], Kernel::support * hcap, limit_growths,
                   immediate_growths);
  if (cfl_violations > 1 && comm->me == 0)
    error->warning(FLERR,
                   "Fix disph/h: the time step exceeded cflcheck times the Courant limit "
                   "on {} steps of this run",
                   cfl_violations);
  for (const RunCount *count : {&nonconverged_run, &clamped_run, &illconditioned_run})
    if (count->total > 0 && comm->me == 0)
      error->warning(FLERR, "Fix disph/h: {} {} in this run", count->total, count->what);
}

double FixDISPHH::compute_vector(int n)
{
  switch (n) {
    case MEAN_ITERATIONS:
      return mean_iterations;
    case NONCONVERGED_RUN:
      return static_cast<double>(nonconverged_run.total);
    case H_CAP:
      return hcap;
    case LIST_SECONDS:
      return list_seconds;
    case SOLVE_SECONDS:
      return solve_seconds;
    case CLAMPED_NOW:
      return static_cast<double>(clamped_now);
    case CLAMPED_RUN:
      return static_cast<double>(clamped_run.total);
    case KAPPA_LARGEST:
      return kappa_now;
    case LIST_BUILDS:
      return static_cast<double>(list_builds);
    case LIST_ROWS: {
      double local = static_cast<double>(list_rows), total;
      MPI_Allreduce(&local, &total, 1, MPI_DOUBLE, MPI_SUM, world);
      return total;
    }
    case LIST_ENTRIES: {    // per row searched in this epoch (every gas particle's: per particle)
      double local[2] = {static_cast<double>(support_list.size()),
                         static_cast<double>(support_list.rows())},
             total[2];
      MPI_Allreduce(local, total, 2, MPI_DOUBLE, MPI_SUM, world);
      return total[1] > 0.0 ? total[0] / total[1] : 0.0;
    }
    case INTERACTING_PAIRS: {    // per particle
      const double local = static_cast<double>(interacting_pairs);
      double total;
      MPI_Allreduce(&local, &total, 1, MPI_DOUBLE, MPI_SUM, world);
      return ngas > 0 ? total / ngas : 0.0;
    }
    default:
      break;
  }
  double hlo = hcap, hhi = 0.0;
  for (int i = 0; i < atom->nlocal; i++) {
    if (!is_gas(i)) continue;
    hlo = std::min(hlo, h[i]);
    hhi = std::max(hhi, h[i]);
  }
  double result;
  if (n == H_SMALLEST)
    MPI_Allreduce(&hlo, &result, 1, MPI_DOUBLE, MPI_MIN, world);
  else
    MPI_Allreduce(&hhi, &result, 1, MPI_DOUBLE, MPI_MAX, world);
  return result;
}

/* h and alpha go to the ghosts: sized as LAMMPS' per-atom arrays */
void FixDISPHH::grow_arrays(int nmax)
{
  memory->grow(h, nmax, "disph/h:h");
  memory->grow(alpha, nmax, "disph/h:alpha");
}

/* the persistent arrays of owned atoms only (the rates of h, the last div v, the
   saved state), grown when an atom index [0, n) needs them: by the callbacks that
   store an atom (set_arrays, copy_arrays, unpack_exchange, unpack_restart) and
   before the loops over the owned atoms */
void FixDISPHH::grow_owned(int n)
{
  if (n <= nmax_owned) return;
  nmax_owned = std::max(n, std::min(atom->nmax, n + n / 8 + 64));
  memory->grow(dlnh_dt, nmax_owned, "disph/h:dlnh_dt");
  memory->grow(history, nmax_owned, NHISTORY, "disph/h:history");
  rate_now.resize(nmax_owned);
  memory->grow(divv_prev, nmax_owned, "disph/h:divv_prev");
  memory->grow(saved, nmax_owned, NSAVED, "disph/h:saved");
}

// atoms created during a run start without h (solved from the limit downwards),
// without a saved state and without alpha (the switch's initial value at the next solve)
void FixDISPHH::set_arrays(int i)
{
  grow_owned(i + 1);
  h[i]       = 0.0;
  dlnh_dt[i] = 0.0;
  for (int k = 0; k < NHISTORY; k++) history[i][k] = 0.0;
  alpha[i]             = ALPHA_UNSET;
  divv_prev[i]         = 0.0;
  saved[i][SAVED_FLAG] = 0.0;
}

void FixDISPHH::copy_arrays(int i, int j, int)
{
  grow_owned(std::max(i, j) + 1);
  h[j]       = h[i];
  dlnh_dt[j] = dlnh_dt[i];
  for (int k = 0; k < NHISTORY; k++) history[j][k] = history[i][k];
  alpha[j]     = alpha[i];
  divv_prev[j] = divv_prev[i];
  for (int k = 0; k < NSAVED; k++) saved[j][k] = saved[i][k];
}

// h, its rate, alpha and the last div v of the switch, the flag of a saved state
// and the state where there is one
int FixDISPHH::pack_exchange(int i, double *buf)
{
  buf[0] = h[i];
  buf[1] = dlnh_dt[i];
  buf[2] = alpha[i];
  buf[3] = divv_prev[i];
  buf[4] = saved[i][SAVED_FLAG];
  for (int k = 0; k < NHISTORY; k++) buf[5 + k] = history[i][k];
  if (buf[4] != 1.0) return NEXCHANGE;
  int m = NEXCHANGE;
  for (int k = 0; k < NSAVED; k++)
    if (k != SAVED_FLAG) buf[m++] = saved[i][k];
  return m;
}

int FixDISPHH::unpack_exchange(int nlocal, double *buf)
{
  grow_owned(nlocal + 1);
  h[nlocal]                 = buf[0];
  dlnh_dt[nlocal]           = buf[1];
  alpha[nlocal]             = buf[2];
  divv_prev[nlocal]         = buf[3];
  saved[nlocal][SAVED_FLAG] = buf[4];
  for (int k = 0; k < NHISTORY; k++) history[nlocal][k] = buf[5 + k];
  if (buf[4] != 1.0) return NEXCHANGE;
  int m = NEXCHANGE;
  for (int k = 0; k < NSAVED; k++)
    if (k != SAVED_FLAG) saved[nlocal][k] = buf[m++];
  return m;
}

// h, the saved state, alpha (the setup recomputes the div v the switch keeps)
int FixDISPHH::pack_restart(int i, double *buf)
{
  buf[0] = NRESTART;
  buf[1] = h[i];
  for (int k = 0; k < NSAVED; k++) buf[2 + k] = saved[i][k];
  buf[2 + NSAVED] = alpha[i];
  return NRESTART;
}

// restart files of earlier versions hold h only, or h and the saved state
void FixDISPHH::unpack_restart(int nlocal, int nth)
{
  grow_owned(nlocal + 1);
  double **extra = atom->extra;
  int m          = 0;
  for (int i = 0; i < nth; i++) m += static_cast<int>(extra[nlocal][m]);
  const int count = static_cast<int>(extra[nlocal][m]);
  h[nlocal]       = extra[nlocal][m + 1];
  dlnh_dt[nlocal] = 0.0;    // the setup computes it (and takes the history from the saved state)
  for (int k = 0; k < NHISTORY; k++) history[nlocal][k] = 0.0;
  for (int k = 0; k < NSAVED; k++) saved[nlocal][k] = 0.0;
  // the saved state of this version, or of the one before the history (its first
  // 13 values, then alpha), or of the one before alpha (those 13 only)
  const int nsaved = count == NRESTART ? NSAVED : count >= 2 + SAVED_FLAG + 1 ? SAVED_FLAG + 1 : 0;
  for (int k = 0; k < nsaved; k++) saved[nlocal][k] = extra[nlocal][m + 2 + k];
  const bool with_alpha = count == NRESTART || count == NRESTART_BEFORE_HISTORY;
  alpha[nlocal]         = with_alpha ? extra[nlocal][m + 2 + nsaved] : ALPHA_UNSET;
  divv_prev[nlocal]     = 0.0;
}

int FixDISPHH::size_restart(int)
{
  return NRESTART;
}

int FixDISPHH::maxsize_restart()
{
  return NRESTART;
}

int FixDISPHH::pack_forward_comm(int n, int *list_, double *buf, int, int *)
{
  // instantiated twice: for group all the test is compiled out
  auto loops = [&](auto gas) {
    // the gas atoms only: the receiver knows which of its ghosts they are (mask)
    int m = 0;
    if (comm_mode == COMM_H) {
      for (int k = 0; k < n; k++)
        if (gas(list_[k])) buf[m++] = h[list_[k]];
      return m;
    }
    if (comm_mode == COMM_VEST) {
      double **vest = atom->vest;
      for (int k = 0; k < n; k++) {
        const int j = list_[k];
        if (!gas(j)) continue;
        buf[m++] = vest[j][0];
        buf[m++] = vest[j][1];
        buf[m++] = vest[j][2];
        buf[m++] = atom->esph[j];
      }
      return m;
    }
    const bool with_switch = pair->viscosity().uses_balsara();
    const bool with_alpha  = pair->viscosity().time_dependent();
    for (int k = 0; k < n; k++) {
      const int j = list_[k];
      if (!gas(j)) continue;
      buf[m++] = h[j];
      buf[m++] = y[j];
      buf[m++] = grad_h_factor[j];
      if (with_switch) buf[m++] = balsara[j];
      if (with_alpha) buf[m++] = alpha[j];
    }
    return m;
  };
  if (all_gas)
    return loops([](int) {
      return true;
    });
  return loops(gas_test());
}

void FixDISPHH::unpack_forward_comm(int n, int first, double *buf)
{
  // instantiated twice: for group all the test is compiled out
  auto loops = [&](auto gas) {
    int m          = 0;
    const int last = first + n;
    if (comm_mode == COMM_H) {
      for (int i = first; i < last; i++)
        if (gas(i)) h[i] = buf[m++];
      return;
    }
    if (comm_mode == COMM_VEST) {
      double **vest = atom->vest;
      for (int i = first; i < last; i++) {
        if (!gas(i)) continue;
        vest[i][0]    = buf[m++];
        vest[i][1]    = buf[m++];
        vest[i][2]    = buf[m++];
        atom->esph[i] = buf[m++];
      }
      return;
    }
    const bool with_switch = pair->viscosity().uses_balsara();
    const bool with_alpha  = pair->viscosity().time_dependent();
    for (int i = first; i < last; i++) {
      if (!gas(i)) continue;
      h[i]             = buf[m++];
      y[i]             = buf[m++];
      grad_h_factor[i] = buf[m++];
      if (with_switch) balsara[i] = buf[m++];
      if (with_alpha) alpha[i] = buf[m++];
    }
  };
  if (all_gas)
    return loops([](int) {
      return true;
    });
  return loops(gas_test());
}

double FixDISPHH::memory_usage()
{
  double bytes = static_cast<double>(atom->nmax) * 2 * sizeof(double) +
                 static_cast<double>(nmax_owned) * (3 + NSAVED) * sizeof(double);
  for (const auto &a : STEP_ARRAYS)
    bytes += static_cast<double>(a.ghosts ? nmax_step : nowned_step) * sizeof(double);
  return bytes + support_list.memory_bytes();
}
