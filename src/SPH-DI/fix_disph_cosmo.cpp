/* SPH-DI fix disph/cosmo. See doc/fix_disph_cosmo.rst for the equations.

   The kick-drift-kick of fix disph/kdk (fix_disph_kdk.cpp), one step for all
   particles, with the factors of the expanding background: over a step from t_n to
   t_n+1 = t_n + dt (a_n, a_half = a(t_n + dt/2), a_n+1)
     w = a_n v_n + f_n/m K(t_n, t_half)          K = int dt/a (gravity kick factor)
     x += w D(t_n, t_n+1)                        D = int dt/a^2 (drift factor)
     esph_n+1 = esph_n + desph_n K(t_n, t_n+1)     predicted for the forces at t_n+1
     ... forces at t_n+1 ...
     v_n+1 = [w + f_n+1/m K(t_half, t_n+1)] / a_n+1
     esph_n+1 = esph_n + desph_n K(t_n, t_half) + desph_n+1 K(t_half, t_n+1)
   as in a kick-drift-kick, but the forces at t_n+1 see the energy predicted there
   (fix sph gives them the energy of t_half, which makes the step first order).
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
#include "force.h"
#include "modify.h"
#include "pair.h"
#include "pair_disph.h"
#include "update.h"
#include "utils.h"

#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;

namespace {
constexpr double PI = 3.14159265358979323846;
// the end counts as reached within this relative distance in a
constexpr double END_TOL = 1.0e-12;
// the box's mean density must match Omega_m rho_crit to this relative accuracy
constexpr double DENSITY_TOL = 1.0e-3;
}    // namespace

FixDISPHCosmo::FixDISPHCosmo(LAMMPS *lmp, int narg, char **arg) :
    FixDISPHKDK(lmp, narg, arg, Derived()), H0(0.0), omega_m(1.0), omega_lambda(0.0), omega_r(0.0),
    a_begin(0.0), a_end(0.0), dlna_max(0.01), soft_max(0.0), gamma(5.0 / 3.0), a_now(0.0),
    a_next(0.0), dlna_last(0.0)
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
    } else if (kw == "softmax") {
      soft_max = number();
      if (!(soft_max > 0.0)) error->all(FLERR, "Fix disph/cosmo: softmax must be > 0, got {}", val);
    } else if (kw == "limiter" || kw == "limitpass" || kw == "forces" || kw == "kspace" ||
               !parse_keyword(kw, val, false)) {
      // (the keywords of time bins do not apply to one step for all)
      error->all(FLERR, "Fix disph/cosmo: unknown keyword '{}'", kw);
    }
    iarg += nval + 1;
  }
  // one step for all: pair disph's comoving factors belong to one interval
  if (max_bin > 0)
    error->all(FLERR,
               "Fix disph/cosmo: bins {} is not available (pair disph scales its forces with "
               "the factors of one step for all particles); use fix disph/kdk for time bins",
               max_bin);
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

  a_now = a_next = a_begin;
  // the LAMMPS time is the cosmic time; the run ends at that of a_end
  update->atime     = cosmo->time(a_now);
  update->atimestep = update->ntimestep;
  has_tend          = true;
  tend              = cosmo->time(a_end);
  size_vector       = 5 + NVECTOR;
  register_callbacks();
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
  FixDISPHKDK::init();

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
  if (soft_max > 0.0 && !softening)
    error->all(FLERR,
               "Fix disph/cosmo: keyword softmax needs a gravity pair style with a softening "
               "length (grav/cut or grav/long)");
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
  const double t_now = cosmo->time(a_now);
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

/* the scale factor at a tick of the present sub-step (the planned end is a_end
   exactly when the step lands there) */
double FixDISPHCosmo::scale_factor_at(IntTime n)
{
  if (n == now_tick()) return a_now;
  if (n == next_tick()) return a_next;
  const double t = time_at(n);
  auto found     = scale_factors.find(t);
  if (found != scale_factors.end()) return found->second;
  const double a = cosmo->scale_factor(t);
  scale_factors.emplace(t, a);
  return a;
}

double FixDISPHCosmo::kick_factor(IntTime lo, IntTime hi)
{
  return cosmo->gravity_kick_factor(scale_factor_at(lo), scale_factor_at(hi));
}

double FixDISPHCosmo::drift_factor(IntTime lo, IntTime hi)
{
  return cosmo->drift_factor(scale_factor_at(lo), scale_factor_at(hi));
}

/* Delta ln a <= dlna */
double FixDISPHCosmo::bound_full_step(double dt)
{
  return std::min(dt, cosmo->time(a_now * std::exp(dlna_max)) - time_at(now_tick()));
}

/* the scale factor at the end of the sub-step, and the factors of the forces there,
   which are used from the middle of this step to half a step (of this size) later */
void FixDISPHCosmo::substep_planned(IntTime now, IntTime next)
{
  scale_factors.clear();
  const double t_next = time_at(next);
  a_next              = lands_on_end() && next == TICKS ? a_end : cosmo->scale_factor(t_next);
  const double dt     = t_next - time_at(now);
  set_force_factors(a_next, cosmo->scale_factor(time_at(now) + 0.5 * dt),
                    cosmo->scale_factor(t_next + 0.5 * dt));
}

void FixDISPHCosmo::substep_done()
{
  dlna_last = std::log(a_next / a_now);
  a_now     = a_next;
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

bool FixDISPHCosmo::at_end() const
{
  return a_now >= a_end * (1.0 - END_TOL);
}

void FixDISPHCosmo::report_end(bool at_setup)
{
  if (comm->me != 0) return;
  if (at_setup)
    error->warning(FLERR, "Fix disph/cosmo: the scale factor {} is already at the end {}: no step",
                   a_now, a_end);
  else
    utils::logmesg(lmp,
                   "Fix disph/cosmo: reached a = {:.10g} (z = {:.10g}) at step {}: run "
                   "stopped\n",
                   a_now, 1.0 / a_now - 1.0, update->ntimestep);
}

double FixDISPHCosmo::compute_scalar()
{
  return a_now;
}

/* a, z, cosmic time, H, Delta ln a of the last step, then those of fix disph/kdk */
double FixDISPHCosmo::compute_vector(int n)
{
  if (n == 0) return a_now;
  if (n == 1) return 1.0 / a_now - 1.0;
  if (n == 2) return time_at(now_tick());
  if (n == 3) return cosmo->hubble(a_now);
  if (n == 4) return dlna_last;
  return FixDISPHKDK::compute_vector(n - 5);
}

void *FixDISPHCosmo::extract(const char *name, int &dim)
{
  if (strcmp(name, "comoving_factors") == 0) {
    dim = 0;
    return &factors;
  }
  return nullptr;
}

void FixDISPHCosmo::save_extra(std::vector<double> &list) const
{
  list.push_back(a_now);
  list.push_back(dlna_last);
}

void FixDISPHCosmo::restore_extra(const char *buf)
{
  double extra[2];
  std::memcpy(extra, buf, sizeof(extra));
  a_now     = extra[0];
  a_next    = a_now;
  dlna_last = extra[1];
}
