/* SPH-DI fix disph/cosmo. See doc/fix_disph_cosmo.rst for the equations.

   One step from t_n to t_n+1 = t_n + dt (a_n, a_half = a(t_n + dt/2), a_n+1):
     w = a_n v_n + f_n/m K(t_n, t_half)          K = int dt/a (gravity kick factor)
     x += w D(t_n, t_n+1)                        D = int dt/a^2 (drift factor)
     esph_n+1 = esph_n + desph_n K(t_n, t_n+1)     predicted for the forces at t_n+1
     ... forces at t_n+1 ...
     v_n+1 = [w + f_n+1/m K(t_half, t_n+1)] / a_n+1
     esph_n+1 += (desph_n+1 - desph_n) K(t_half, t_n+1)
   so esph_n+1 = esph_n + desph_n K(t_n, t_half) + desph_n+1 K(t_half, t_n+1) as in a
   kick-drift-kick, but the forces at t_n+1 see the energy predicted there (fix sph
   gives them the energy of t_half, which makes the step first order).
   f and desph are what pair disph, the gravity pair style and kspace sum: the
   comoving gravity force is kicked with K exactly; pair disph scales its pressure
   force, viscous force and viscous heating by the ratios of their own factors to K
   over the interval the force is used in (SPHDI::ComovingFactors), so all of them
   go through this single kick. */

#include "fix_disph_cosmo.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "fix_disph_h.h"
#include "force.h"
#include "memory.h"
#include "modify.h"
#include "output.h"
#include "pair.h"
#include "pair_disph.h"
#include "timer.h"
#include "update.h"
#include "utils.h"

#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;
using namespace FixConst;

namespace {
constexpr double PI     = 3.14159265358979323846;
constexpr double BIG_DT = 1.0e300;
// the end counts as reached within this relative distance in a
constexpr double END_TOL = 1.0e-12;
// the box's mean density must match Omega_m rho_crit to this relative accuracy
constexpr double DENSITY_TOL = 1.0e-3;
}    // namespace

FixDISPHCosmo::FixDISPHCosmo(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), H0(0.0), omega_m(1.0), omega_lambda(0.0), omega_r(0.0), a_begin(0.0),
    a_end(0.0), dlna_max(0.01), cfl(0.3), accel_eta(0.0), soft_max(0.0), gamma(5.0 / 3.0),
    a_now(0.0), t_now(0.0), a_half(0.0), a_next(0.0), t_next(0.0), kick_first(0.0),
    kick_second(0.0), drift(0.0), dlna_last(0.0), reached_end(false), stopped_run(false),
    fix_h(nullptr), softening(nullptr), desph_prev(nullptr)
{
  int iarg = 3;
  while (iarg < narg) {
    const std::string kw = arg[iarg];
    const int nval       = (kw == "begin" || kw == "end") ? 2 : 1;
    if (iarg + nval >= narg)
      error->all(FLERR, "Fix disph/cosmo: keyword '{}' needs {} value(s)", kw, nval);
    const char *val = arg[iarg + 1];
    auto number     = [&]() {
      return utils::numeric(FLERR, val, false, lmp);
    };
    if (kw == "H0") {
      H0 = number();
      if (!(H0 > 0.0)) error->all(FLERR, "Fix disph/cosmo: H0 must be > 0, got {}", val);
    } else if (kw == "omega_m") {
      omega_m = number();
      if (!(omega_m >= 0.0))
        error->all(FLERR, "Fix disph/cosmo: omega_m must be >= 0, got {}", val);
    } else if (kw == "omega_lambda") {
      omega_lambda = number();
    } else if (kw == "omega_r") {
      omega_r = number();
      if (!(omega_r >= 0.0))
        error->all(FLERR, "Fix disph/cosmo: omega_r must be >= 0, got {}", val);
    } else if (kw == "begin") {
      a_begin = scale_factor_keyword(val, arg[iarg + 2], "begin");
    } else if (kw == "end") {
      a_end = scale_factor_keyword(val, arg[iarg + 2], "end");
    } else if (kw == "dlna") {
      dlna_max = number();
      if (!(dlna_max > 0.0 && dlna_max <= 1.0))
        error->all(FLERR, "Fix disph/cosmo: dlna must be in (0,1], got {}", val);
    } else if (kw == "cfl") {
      cfl = number();
      if (!(cfl >= 0.0 && cfl <= 1.0))
        error->all(FLERR, "Fix disph/cosmo: cfl must be in [0,1] (0: no CFL limit), got {}", val);
    } else if (kw == "accel") {
      accel_eta = number();
      if (!(accel_eta > 0.0))
        error->all(FLERR, "Fix disph/cosmo: accel ETA must be > 0, got {}", val);
    } else if (kw == "softmax") {
      soft_max = number();
      if (!(soft_max > 0.0)) error->all(FLERR, "Fix disph/cosmo: softmax must be > 0, got {}", val);
    } else {
      error->all(FLERR, "Fix disph/cosmo: unknown keyword '{}'", kw);
    }
    iarg += nval + 1;
  }
  if (!(H0 > 0.0)) error->all(FLERR, "Fix disph/cosmo: keyword H0 is required");
  if (!(a_begin > 0.0)) error->all(FLERR, "Fix disph/cosmo: keyword begin (a or z) is required");
  if (!(a_end > 0.0)) error->all(FLERR, "Fix disph/cosmo: keyword end (a or z) is required");
  if (!(a_end > a_begin))
    error->all(FLERR, "Fix disph/cosmo: the end scale factor {} must be larger than the begin {}",
               a_end, a_begin);
  try {
    cosmo = std::make_unique<SPHDI::Cosmology>(H0, omega_m, omega_lambda, omega_r, a_end);
  } catch (std::invalid_argument &e) {
    error->all(FLERR, "Fix disph/cosmo: {}", e.what());
  }

  a_now = a_begin;
  t_now = cosmo->time(a_now);
  // the LAMMPS time is the cosmic time
  update->atime     = t_now;
  update->atimestep = update->ntimestep;

  grow_arrays(atom->nmax);
  atom->add_callback(Atom::GROW);

  time_integrate      = 1;
  restart_global      = 1;
  scalar_flag         = 1;
  vector_flag         = 1;
  size_vector         = 5;
  extscalar           = 0;
  extvector           = 0;
  global_freq         = 1;
  dynamic_group_allow = 0;
  maxexchange         = 1;
}

FixDISPHCosmo::~FixDISPHCosmo()
{
  atom->delete_callback(id, Atom::GROW);
  memory->destroy(desph_prev);
}

/* the energy rate of the first half kick, kept to the end of the step (atoms may
   migrate in between) */
void FixDISPHCosmo::grow_arrays(int nmax)
{
  memory->grow(desph_prev, nmax, "disph/cosmo:desph_prev");
}

void FixDISPHCosmo::copy_arrays(int i, int j, int)
{
  desph_prev[j] = desph_prev[i];
}

int FixDISPHCosmo::pack_exchange(int i, double *buf)
{
  buf[0] = desph_prev[i];
  return 1;
}

int FixDISPHCosmo::unpack_exchange(int nlocal, double *buf)
{
  desph_prev[nlocal] = buf[0];
  return 1;
}

/* begin|end a VALUE or begin|end z VALUE */
double FixDISPHCosmo::scale_factor_keyword(const char *kind, const char *value, const char *keyword)
{
  const double v = utils::numeric(FLERR, value, false, lmp);
  if (strcmp(kind, "a") == 0) {
    if (!(v > 0.0)) error->all(FLERR, "Fix disph/cosmo: {} a must be > 0, got {}", keyword, value);
    return v;
  }
  if (strcmp(kind, "z") == 0) {
    if (!(v > -1.0))
      error->all(FLERR, "Fix disph/cosmo: {} z must be > -1, got {}", keyword, value);
    return 1.0 / (1.0 + v);
  }
  error->all(FLERR, "Fix disph/cosmo: {} takes 'a VALUE' or 'z VALUE', got '{}'", keyword, kind);
  return 0.0;
}

int FixDISPHCosmo::setmask()
{
  return INITIAL_INTEGRATE | FINAL_INTEGRATE | END_OF_STEP;
}

void FixDISPHCosmo::init()
{
  if (domain->dimension != 3)
    error->all(FLERR, "Fix disph/cosmo needs a 3d simulation (dimension 3), got dimension {}",
               domain->dimension);
  if (!domain->xperiodic || !domain->yperiodic || !domain->zperiodic)
    error->all(FLERR, "Fix disph/cosmo needs a box periodic in x, y and z (comoving coordinates)");
  if (domain->box_change)
    error->all(FLERR, "Fix disph/cosmo: the box must not change (it is fixed in comoving units)");
  if (strcmp(update->unit_style, "lj") != 0)
    error->all(FLERR,
               "Fix disph/cosmo needs units lj, with the astrophysical units of its doc page "
               "(e.g. Mpc, 1e10 Msun, km/s), got units {}",
               update->unit_style);
  for (const char *other : {"^sph$", "^sph/stationary$", "^disph/dt$", "^nve", "^nvt", "^npt"})
    if (!modify->get_fix_by_style(other).empty())
      error->all(FLERR,
                 "Fix disph/cosmo integrates the particles and sets the time step itself: remove "
                 "fix {}",
                 modify->get_fix_by_style(other)[0]->style);
  if (modify->get_fix_by_style("^disph/cosmo$").size() != 1)
    error->all(FLERR, "Fix disph/cosmo: only one fix disph/cosmo may be defined");

  // the gas: one adiabatic index (the a-scalings of the SPH terms depend on it); the
  // gas types are those with a pair disph coefficient (dark matter has none)
  auto *pair = dynamic_cast<PairDISPH *>(force->pair_match("^disph$", 0));
  if (pair) {
    int first = 0;
    for (int t = 1; t <= atom->ntypes; t++) {
      if (!pair->is_gas_type(t)) continue;
      if (first == 0) {
        first = t;
        gamma = pair->gamma_of(t);
      } else if (pair->gamma_of(t) != gamma)
        error->all(
            FLERR,
            "Fix disph/cosmo needs one gamma for all gas types, got {} (type {}) and {} (type {})",
            gamma, first, pair->gamma_of(t), t);
    }
  }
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
  if ((soft_max > 0.0 || accel_eta > 0.0) && !softening)
    error->all(FLERR,
               "Fix disph/cosmo: keyword {} needs a gravity pair style with a softening "
               "length (grav/cut or grav/long)",
               soft_max > 0.0 ? "softmax" : "accel");
  // the comoving softening lengths as given (kept from the first run: later runs
  // find the values this fix has set)
  if (softening && softening_comoving.empty()) {
    const int n = atom->ntypes;
    for (int i = 1; i <= n; i++)
      for (int j = 1; j <= n; j++) softening_comoving.push_back(softening[i][j]);
  }
  check_consistency();

  // the forces of the setup are used over the first half step (of Delta ln a =
  // dlna: the CFL limit is not known before them)
  factors.active     = true;
  const double a_try = std::min(a_now * std::exp(dlna_max), a_end);
  const double dt    = std::max(cosmo->time(a_try) - t_now, 0.0);
  const double a_hi  = dt > 0.0 ? cosmo->scale_factor(t_now + 0.5 * dt) : a_now;
  set_force_factors(a_now, a_now, a_hi);
  if (dt > 0.0) update->dt = dt;
  update->dt_default = 0;
}

/* Omega_m is the mean density of the box in units of the critical density
   3 H0^2 / (8 pi G): with gravity both are known, and a mismatch is a unit mix */
void FixDISPHCosmo::check_consistency()
{
  if (!force->pair) return;
  int dim = -1;
  auto *G = static_cast<double *>(force->pair->extract("G", dim));
  if (!G || dim != 0) return;
  double mass_local = 0.0, mass = 0.0;
  for (int i = 0; i < atom->nlocal; i++)
    mass_local += atom->rmass_flag ? atom->rmass[i] : atom->mass[atom->type[i]];
  MPI_Allreduce(&mass_local, &mass, 1, MPI_DOUBLE, MPI_SUM, world);
  const double density  = mass / (domain->xprd * domain->yprd * domain->zprd);
  const double expected = omega_m * 3.0 * H0 * H0 / (8.0 * PI * (*G));
  if (!(std::fabs(density - expected) <= DENSITY_TOL * expected))
    error->all(FLERR,
               "Fix disph/cosmo: the box's mean comoving density {:.8g} is not omega_m {} times "
               "the critical density 3 H0^2/(8 pi G) = {:.8g} (H0 = {}, G = {} of the pair "
               "style): H0, G, the masses and the box length are in inconsistent units (see the "
               "doc page for the astrophysical units), or omega_m does not describe the box",
               density, omega_m, expected / omega_m, H0, *G);
}

void FixDISPHCosmo::setup(int)
{
  reached_end = a_now >= a_end * (1.0 - END_TOL);
  if (reached_end) {
    if (comm->me == 0)
      error->warning(FLERR,
                     "Fix disph/cosmo: the scale factor {} is already at the end {}: no step",
                     a_now, a_end);
    stop_run();
    return;
  }
  schedule_step();
}

/* the coming step: its length (the limits of choose_dt), its scale factors and
   kick factors, and a thermo line when it ends the run */
void FixDISPHCosmo::schedule_step()
{
  const double dt = choose_dt();
  plan_step(dt);
  set_dt(dt);
  if (a_next == a_end) thermo_at_end();
}

/* the run ends after the coming step: a thermo line for it (LAMMPS would print
   the last one at the last step of the run command), with its energies tallied */
void FixDISPHCosmo::thermo_at_end()
{
  const bigint last = update->ntimestep + 1;
  if (output->next_thermo > last) {
    output->next_thermo = last;
    output->next        = std::min(output->next, last);
    modify->addstep_compute(last);
  }
}

/* the largest step allowed at (a_now, t_now): Delta ln a <= dlna, the physical CFL
   limit cfl min_i 2 a h_i / v_sig,i (h comoving, v_sig physical), the acceleration
   limit, landing on the end */
double FixDISPHCosmo::choose_dt()
{
  double a_try = a_now * std::exp(dlna_max);
  double dt    = cosmo->time(a_try) - t_now;
  if (fix_h && cfl > 0.0) {
    double local       = BIG_DT, global;
    const double *h    = fix_h->h;
    const double *vsig = fix_h->signal_velocity;
    for (int i = 0; i < atom->nlocal; i++)
      if ((atom->mask[i] & groupbit) && vsig[i] > 0.0)
        local = std::min(local, cfl * 2.0 * a_now * h[i] / vsig[i]);
    MPI_Allreduce(&local, &global, 1, MPI_DOUBLE, MPI_MIN, world);
    if (global < dt) {
      dt    = global;
      a_try = cosmo->scale_factor(t_now + dt);
    }
  }
  if (softening && accel_eta > 0.0) {
    // the N-body criterion in physical units: dt_i = ETA sqrt(eps_i / |g_i|) with the
    // physical softening a eps_i and the physical acceleration of the summed force
    // (dw/dt = f/(m a), so |g| = |f| / (m a^2)): dt_i = ETA sqrt(eps_i a^3 m / |f|)
    double local    = BIG_DT, global;
    double **f      = atom->f;
    const int *type = atom->type;
    for (int i = 0; i < atom->nlocal; i++) {
      if (!(atom->mask[i] & groupbit)) continue;
      const double m = atom->rmass_flag ? atom->rmass[i] : atom->mass[type[i]];
      const double fmag =
          force->ftm2v * std::sqrt(f[i][0] * f[i][0] + f[i][1] * f[i][1] + f[i][2] * f[i][2]);
      const double eps = softening[type[i]][type[i]];
      if (fmag > 0.0 && eps > 0.0)
        local = std::min(local, accel_eta * std::sqrt(eps * a_now * a_now * a_now * m / fmag));
    }
    MPI_Allreduce(&local, &global, 1, MPI_DOUBLE, MPI_MIN, world);
    if (global < dt) {
      dt    = global;
      a_try = cosmo->scale_factor(t_now + dt);
    }
  }
  const double t_end     = cosmo->time(a_end);
  const double remaining = t_end - t_now;
  if (a_try >= a_end || remaining <= dt) {
    a_next = a_end;
    return remaining;
  }
  // two equal steps rather than a sliver at the end
  if (remaining < 2.0 * dt) {
    dt    = 0.5 * remaining;
    a_try = cosmo->scale_factor(t_now + dt);
  }
  a_next = a_try;
  return dt;
}

/* the factors of the step from (a_now, t_now) to a_next = a(t_now + dt) */
void FixDISPHCosmo::plan_step(double dt)
{
  t_next      = t_now + dt;
  a_half      = cosmo->scale_factor(t_now + 0.5 * dt);
  kick_first  = cosmo->gravity_kick_factor(a_now, a_half);
  kick_second = cosmo->gravity_kick_factor(a_half, a_next);
  drift       = cosmo->drift_factor(a_now, a_next);
  // the forces at a_next are used from a_half to half a step (of this size) later
  set_force_factors(a_next, a_half, cosmo->scale_factor(t_next + 0.5 * dt));
}

/* what pair disph and fix disph/h need for forces at a_force, which are kicked over
   [a_lo, a_hi]; the softening for a_force */
void FixDISPHCosmo::set_force_factors(double a_force, double a_lo, double a_hi)
{
  const double eps     = 3.0 * (gamma - 1.0);
  factors.length_scale = a_force;
  factors.hubble_flow  = cosmo->hubble(a_force) * a_force;
  factors.sound_scale  = std::pow(a_force, -0.5 * eps);
  if (a_hi > a_lo) {
    const double kick      = cosmo->gravity_kick_factor(a_lo, a_hi);
    factors.pressure_force = cosmo->kick_integral(a_lo, a_hi, eps) / kick;
    factors.viscous_force  = cosmo->kick_integral(a_lo, a_hi, 0.0) / kick;
    factors.viscous_heat   = cosmo->kick_integral(a_lo, a_hi, 1.0 - eps) / kick;
  } else {
    factors.pressure_force = std::pow(a_force, 1.0 - eps);
    factors.viscous_force  = a_force;
    factors.viscous_heat   = std::pow(a_force, eps);
  }
  if (softening && soft_max > 0.0) {
    const int n = atom->ntypes;
    for (int i = 1; i <= n; i++)
      for (int j = 1; j <= n; j++)
        softening[i][j] = std::min(softening_comoving[(i - 1) * n + (j - 1)], soft_max / a_force);
  }
}

/* the protocol of fix dt/reset; the LAMMPS time is set to the cosmic time t_now */
void FixDISPHCosmo::set_dt(double dt)
{
  update->atime      = t_now;
  update->atimestep  = update->ntimestep;
  update->dt         = dt;
  update->dt_default = 0;
  if (force->pair) force->pair->reset_dt();
  for (auto &ifix : modify->get_fix_list()) ifix->reset_dt();
  output->reset_dt();
}

void FixDISPHCosmo::initial_integrate(int)
{
  double **x          = atom->x;
  double **v          = atom->v;
  double **f          = atom->f;
  double **vest       = atom->vest;
  double *esph        = atom->esph;
  const double *desph = atom->desph;
  const int *mask     = atom->mask;
  // the gas (the group of fix disph/h) also has vest and esph; dark matter x and v only
  const bool sph          = fix_h && atom->esph_flag && atom->vest_flag;
  const double k1         = kick_first * force->ftm2v;
  const double k12        = (kick_first + kick_second) * force->ftm2v;
  const double inv_a_next = 1.0 / a_next;
  for (int i = 0; i < atom->nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    const double minv = 1.0 / (atom->rmass_flag ? atom->rmass[i] : atom->mass[atom->type[i]]);
    const bool gas    = sph && fix_h->is_gas(i);
    for (int k = 0; k < 3; k++) {
      const double w0 = a_now * v[i][k];
      const double w  = w0 + k1 * minv * f[i][k];
      // the peculiar velocity predicted at a_next for the SPH forces (as fix sph)
      if (gas) vest[i][k] = (w0 + k12 * minv * f[i][k]) * inv_a_next;
      x[i][k] += w * drift;
      v[i][k] = w * inv_a_next;
    }
    // the energy at t_n+1 predicted for the forces there (as vest), completed by
    // final_integrate with the rate of the new forces
    if (gas) {
      desph_prev[i] = desph[i];
      esph[i] += k12 * desph[i];
    }
  }
}

void FixDISPHCosmo::final_integrate()
{
  double **v          = atom->v;
  double **f          = atom->f;
  double *esph        = atom->esph;
  const double *desph = atom->desph;
  const int *mask     = atom->mask;
  const bool sph      = fix_h && atom->esph_flag;
  const double k2     = kick_second * force->ftm2v / a_next;
  const double k2e    = kick_second * force->ftm2v;
  for (int i = 0; i < atom->nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    const double minv = 1.0 / (atom->rmass_flag ? atom->rmass[i] : atom->mass[atom->type[i]]);
    for (int k = 0; k < 3; k++) v[i][k] += k2 * minv * f[i][k];
    if (sph && fix_h->is_gas(i)) esph[i] += k2e * (desph[i] - desph_prev[i]);
  }
}

void FixDISPHCosmo::end_of_step()
{
  dlna_last = std::log(a_next / a_now);
  a_now     = a_next;
  t_now     = t_next;
  if (a_now >= a_end * (1.0 - END_TOL)) {
    reached_end       = true;
    update->atime     = t_now;
    update->atimestep = update->ntimestep;
    if (comm->me == 0)
      utils::logmesg(lmp,
                     "Fix disph/cosmo: reached a = {:.10g} (z = {:.10g}) at step {}: run "
                     "stopped\n",
                     a_now, 1.0 / a_now - 1.0, update->ntimestep);
    stop_run();
    return;
  }
  schedule_step();
}

/* end the run after this step, as fix halt does (the timeout flag of the run loop) */
void FixDISPHCosmo::stop_run()
{
  timer->force_timeout();
  stopped_run = true;
}

/* the flag would end every later run at once: restore it (a timeout the user set
   with the timer command keeps its original value) */
void FixDISPHCosmo::post_run()
{
  if (stopped_run) timer->reset_timeout();
  stopped_run = false;
}

double FixDISPHCosmo::compute_scalar()
{
  return a_now;
}

/* a, z, cosmic time, H, Delta ln a of the last step */
double FixDISPHCosmo::compute_vector(int n)
{
  if (n == 0) return a_now;
  if (n == 1) return 1.0 / a_now - 1.0;
  if (n == 2) return t_now;
  if (n == 3) return cosmo->hubble(a_now);
  return dlna_last;
}

void *FixDISPHCosmo::extract(const char *name, int &dim)
{
  if (strcmp(name, "comoving_factors") == 0) {
    dim = 0;
    return &factors;
  }
  return nullptr;
}

void FixDISPHCosmo::write_restart(FILE *fp)
{
  if (comm->me != 0) return;
  const double state = a_now;
  const int size     = sizeof(double);
  fwrite(&size, sizeof(int), 1, fp);
  fwrite(&state, sizeof(double), 1, fp);
}

void FixDISPHCosmo::restart(char *buf)
{
  double state;
  std::memcpy(&state, buf, sizeof(double));
  a_now = state;
  t_now = cosmo->time(a_now);
  // the constructor set the LAMMPS time to the begin: back to the restart's
  update->atime     = t_now;
  update->atimestep = update->ntimestep;
}
