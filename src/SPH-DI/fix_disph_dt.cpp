/* SPH-DI fix disph/dt. dt_i = CFL * 2 h_i / v_sig,i with
   v_sig,i = max_j (c_i + c_j - beta min(w_ij, 0)) over the neighbors inside 2 h_i
   (at least 2 c_i), computed by fix disph/h; the global dt is the minimum, clamped
   to [dtmin, dtmax]. The new dt applies from the next step; it is shortened so the
   step ends on the next output time of a dump with dump_modify every/time. */

#include "fix_disph_dt.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "fix_disph_h.h"
#include "force.h"
#include "input.h"
#include "modify.h"
#include "output.h"
#include "pair.h"
#include "timer.h"
#include "update.h"
#include "utils.h"
#include "variable.h"

#include <algorithm>
#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;
using namespace FixConst;

static constexpr double BIG_DT = 1.0e300;
// an output time closer than this fraction of the step counts as reached (the dump's
// own test, Output::calculate_next_dump, allows 1e-6 of a step)
static constexpr double REACHED = 1.0e-6;

FixDISPHDt::FixDISPHDt(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), cfl(0.3), dtmin(0.0), dtmax(0.0), accel_eta(0.0), softening(nullptr),
    laststep_dt(0.0), land_on_dumps(true), has_tend(false), tend(0.0), stopped(false),
    fix_h(nullptr)
{
  if (narg < 4) error->all(FLERR, "Illegal fix disph/dt command: fix ID group disph/dt CFL ...");
  cfl = utils::numeric(FLERR, arg[3], false, lmp);
  if (!(cfl > 0.0 && cfl <= 1.0))
    error->all(FLERR, "Fix disph/dt: CFL must be in (0,1], got {}", arg[3]);
  int iarg = 4;
  while (iarg < narg) {
    const std::string kw = arg[iarg];
    if (iarg + 1 >= narg) error->all(FLERR, "Fix disph/dt: keyword '{}' needs a value", kw);
    if (kw == "dumptimes") {
      land_on_dumps = utils::logical(FLERR, arg[iarg + 1], false, lmp) == 1;
      iarg += 2;
      continue;
    }
    const double val = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
    if (kw == "tend") {
      has_tend = true;
      tend     = val;
    } else if (kw == "dtmin") {
      if (val < 0.0) error->all(FLERR, "Fix disph/dt: dtmin must be >= 0, got {}", arg[iarg + 1]);
      dtmin = val;
    } else if (kw == "dtmax") {
      if (!(val > 0.0)) error->all(FLERR, "Fix disph/dt: dtmax must be > 0, got {}", arg[iarg + 1]);
      dtmax = val;
    } else if (kw == "accel") {
      if (!(val > 0.0))
        error->all(FLERR, "Fix disph/dt: accel ETA must be > 0, got {}", arg[iarg + 1]);
      accel_eta = val;
    } else {
      error->all(FLERR, "Fix disph/dt: unknown keyword '{}'", kw);
    }
    iarg += 2;
  }
  if (dtmax > 0.0 && dtmin > dtmax)
    error->all(FLERR, "Fix disph/dt: dtmin {} is larger than dtmax {}", dtmin, dtmax);
  scalar_flag = 1;
  extscalar   = 0;
  global_freq = 1;
  nevery      = 1;
}

int FixDISPHDt::setmask()
{
  return END_OF_STEP;
}

void FixDISPHDt::init()
{
  auto fixes = modify->get_fix_by_style("^disph/h$");
  if (fixes.size() != 1) error->all(FLERR, "Fix disph/dt requires fix disph/h");
  fix_h = dynamic_cast<FixDISPHH *>(fixes[0]);
  fix_h->request_signal_velocity();
  softening = nullptr;
  if (accel_eta > 0.0) {
    int dim = -1;
    if (force->pair) softening = static_cast<double **>(force->pair->extract("softening", dim));
    if (!softening || dim != 2)
      error->all(FLERR,
                 "Fix disph/dt: keyword accel needs a pair style with a gravitational softening "
                 "length (pair grav/cut or grav/long)");
  }
}

void FixDISPHDt::setup(int)
{
  stopped = false;
  end_of_step();
}

void FixDISPHDt::post_run()
{
  if (stopped) timer->reset_timeout();
  stopped = false;
}

/* the simulation time at the end of this step (update->atime is that of the
   last change of dt) */
double FixDISPHDt::current_time() const
{
  return update->atime + (update->ntimestep - update->atimestep) * update->dt;
}

void FixDISPHDt::end_of_step()
{
  const double now = current_time();
  // the step that ended on tend (its length was set for that) ends the run, the
  // way fix halt does: LAMMPS' run loop stops before its next step. The next step
  // is still computed below, as for any step (the output schedules depend on it)
  if (has_tend && now >= tend - REACHED * update->dt) {
    if (!stopped && update->nsteps > 0 && comm->me == 0) {
      if (update->setupflag)
        utils::logmesg(lmp,
                       "Fix disph/dt: the run starts at time {:.15g}, at or after tend = {}: "
                       "it ends at once\n",
                       now, tend);
      else
        utils::logmesg(lmp, "Fix disph/dt: the run ends at time {:.15g} = tend at step {}\n", now,
                       update->ntimestep);
    }
    stopped = true;
    timer->force_timeout();
    // the last step of the run prints its thermo row, as the last step of a run
    // that ends on its step count does (its energy computes were scheduled for it
    // at the end of the step before, below)
    if (!update->setupflag) {
      output->next_thermo = update->ntimestep;
      output->next        = std::min(output->next, output->next_thermo);
    }
  }
  // the computes of a time-based dump written at the end of this step are
  // evaluated afresh (LAMMPS schedules them by step, which a changing dt moves):
  // without this the dump could write a per-atom compute of an earlier step
  modify->clearstep_compute();
  // the Courant limit of fix disph/h (which computes the signal velocities for it)
  const double courant = fix_h->local_courant_limit(atom->nlocal, cfl);
  double dt_local      = courant < FixDISPHH::NO_COURANT_LIMIT ? courant : BIG_DT;
  if (softening) {
    // acceleration criterion of N-body codes: dt_i = ETA sqrt(h_soft / |a_i|), with the
    // total acceleration a_i = f_i / m_i and the softening length of the particle's type
    double **f      = atom->f;
    const int *type = atom->type;
    for (int i = 0; i < atom->nlocal; i++) {
      const double m = atom->rmass_flag ? atom->rmass[i] : atom->mass[type[i]];
      const double a =
          force->ftm2v * std::sqrt(f[i][0] * f[i][0] + f[i][1] * f[i][1] + f[i][2] * f[i][2]) / m;
      const double hs = softening[type[i]][type[i]];
      if (a > 0.0 && hs > 0.0) dt_local = std::min(dt_local, accel_eta * std::sqrt(hs / a));
    }
  }
  double dt;
  MPI_Allreduce(&dt_local, &dt, 1, MPI_DOUBLE, MPI_MIN, world);
  if (dt >= BIG_DT) return;
  if (dtmin > 0.0) dt = std::max(dt, dtmin);
  if (dtmax > 0.0) dt = std::min(dt, dtmax);
  dt          = land_on_next_time(dt, now);
  laststep_dt = dt;
  // the next step ends on tend and prints its thermo row: its energies are tallied
  if (has_tend && !stopped && now + dt >= tend - REACHED * dt)
    modify->addstep_compute(update->ntimestep + 1);
  if (dt == update->dt) return;

  // the protocol of fix dt/reset: keep the elapsed time right, then tell everyone
  update->update_time();
  update->dt         = dt;
  update->dt_default = 0;
  if (force->pair) force->pair->reset_dt();
  for (auto &ifix : modify->get_fix_list()) ifix->reset_dt();
  output->reset_dt();
}

/* The step that ends on the next output time of the time-based dumps (with
   dumptimes) or on tend when the step dt would cross it; two equal steps when it
   would cross within 2 dt, so no sliver of a step is left.  For 'every/time Delta'
   the output times are the multiples of Delta (as LAMMPS counts them); for
   'every/time v_name' the dump's next time, or the variable's value when the dump
   has not evaluated it since the last output. */
double FixDISPHDt::land_on_next_time(double dt, double now) const
{
  const double reached = now + REACHED * dt;
  double next          = BIG_DT;
  if (has_tend && tend > reached) next = tend;
  for (int i = 0; land_on_dumps && i < output->ndump; i++) {
    if (!output->mode_dump[i]) continue;
    const double delta = output->every_time_dump[i];
    double t           = output->next_time_dump[i];
    if (delta > 0.0) {
      t = delta * (std::floor(reached / delta) + 1.0);
    } else if (t <= reached && output->ivar_dump[i] >= 0) {
      // the dump has not yet asked its variable for the time after this step's (it
      // does so only when it writes, after this fix): ask it now, as it will
      t = input->variable->compute_equal(output->ivar_dump[i]);
    }
    if (t > reached) next = std::min(next, t);
  }
  if (next >= BIG_DT) return dt;
  const double remaining = next - now;
  if (remaining <= dt) return remaining;
  if (remaining < 2.0 * dt) return 0.5 * remaining;
  return dt;
}

double FixDISPHDt::compute_scalar()
{
  return laststep_dt;
}
