/* -*- c++ -*- SPH-DI fix disph/kdk: the package's kick-drift-kick integrator, with
   one time step for all particles or individual power-of-two time steps (time bins).

   Every particle in bin k takes the step dt_max / 2^k on the integer timeline of
   sphdi_timebins.h: it is kicked at the start and at the end of its own step (with
   the force of that time), all particles are drifted on every sub-step, and the
   velocities and energies of the particles inside a step are predicted to the time
   of each force evaluation. The step of each particle comes from its own CFL and
   acceleration limits; the limiter of Saitoh & Makino (2009) keeps neighbors within
   `limiter` bins and wakes a particle whose neighbor needs a much smaller step.

   The drift and kick factors of a time interval and the velocity scale are virtual:
   dt and 1 in a static box (this style), the integrals of the expanding background
   in fix disph/cosmo, which derives from this class (one loop for both). See
   doc/fix_disph_kdk.rst. */
#ifdef FIX_CLASS
// clang-format off
FixStyle(disph/kdk,FixDISPHKDK);
// clang-format on
#else

#  ifndef SPHDI_FIX_DISPH_KDK_H
#    define SPHDI_FIX_DISPH_KDK_H

#    include "fix.h"
#    include "sphdi_timebins.h"
#    include "update.h"

#    include <string>
#    include <vector>

namespace LAMMPS_NS {

class FixDISPHH;

class FixDISPHKDK : public Fix {
 public:
  FixDISPHKDK(class LAMMPS *, int, char **);
  ~FixDISPHKDK() override;
  int setmask() override;
  void init() override;
  void setup(int) override;
  void initial_integrate(int) override;
  void final_integrate() override;
  void end_of_step() override;
  void post_run() override;
  double compute_scalar() override;
  double compute_vector(int) override;
  void write_restart(FILE *) override;
  void restart(char *) override;
  void grow_arrays(int) override;
  void copy_arrays(int, int, int) override;
  int pack_exchange(int, double *) override;
  int unpack_exchange(int, double *) override;
  int pack_restart(int, double *) override;
  void unpack_restart(int, int) override;
  int size_restart(int) override;
  int maxsize_restart() override;
  int pack_forward_comm(int, int *, double *, int, int *) override;
  void unpack_forward_comm(int, int, double *) override;
  int pack_reverse_comm(int, int, double *) override;
  void unpack_reverse_comm(int, int *, double *) override;
  double memory_usage() override;

  // the per-atom state (columns of the per-atom array; the first four are the
  // fix's per-atom output f_ID[1..4]): bin, the tick the velocity and energy are
  // kicked to, the tick the step ends at, the tick it began at, the kicked
  // (canonical) velocity, the force and energy rate of the start of the step, the
  // kicked energy, and (forces active) fix disph/h's sums of the particle's last
  // solve, which an inactive particle keeps: y, the grad-h factor, the Balsara
  // factor, the number density, the signal velocity, the rate of h, and the h
  // they belong to (y and the number density are predicted from it, ~ h^-D)
  enum {
    BIN,
    KICKED,
    END,
    BEGIN,
    W,
    F     = W + 3,
    DESPH = F + 3,
    EKICK,
    SUMS,
    NSUMS  = 7,
    FLONG  = SUMS + NSUMS,    // kspace sync: the kspace force of the last full synchronisation
    NSTATE = FLONG + 3
  };
  // forces, energy rates and SPH sums for the active particles only (keyword forces
  // active, with bins > 0): pair disph and fix disph/h ask is_active for owned atoms
  bool active_only() const { return active_forces && max_bin > 0; }
  // whether owned atom i ends its step at the coming force evaluation (at the setup
  // of a run: begins one now, or the state is new)
  bool is_active(int i) const
  {
    return update->setupflag ? (!started || state[i][BEGIN] == static_cast<double>(now))
                             : state[i][END] == static_cast<double>(next);
  }
  // the sums fix disph/h keeps for an inactive particle (they move with it)
  double *kept_sums(int i) { return state[i] + SUMS; }

  // the elements of the global vector of this style (f_ID[k + 1] is element k)
  enum { UPDATES, SUBSTEPS, DT_MAX, DEEPEST, WAKEUPS, TICK, NVECTOR };

 protected:
  using IntTime                  = SPHDI::IntTime;
  static constexpr IntTime TICKS = SPHDI::TimeBins::TICKS_PER_MAX;

  struct Derived {};    // the constructor of a derived style, which parses its own line
  FixDISPHKDK(class LAMMPS *, int, char **, Derived);
  // the keywords of every style of this class: cfl, accel, dtmax, tend (with_tend),
  // bins, limiter; false for a keyword it does not know
  bool parse_keyword(const std::string &kw, const char *val, bool with_tend = true);
  void register_callbacks();

  // the background, over the ticks lo .. hi of the present timeline (hi < lo: the
  // negative): int dt (kick) and int dt (drift) of a static box; and the scale s of
  // the canonical velocity w = s v (1 in a static box)
  virtual double kick_factor(IntTime lo, IntTime hi) { return time_span(lo, hi); }
  virtual double drift_factor(IntTime lo, IntTime hi) { return time_span(lo, hi); }
  virtual double velocity_scale(IntTime) { return 1.0; }
  // the acceleration limit dt_i = ETA sqrt(eps_i scale m_i / |f_i|) (physical units)
  virtual double acceleration_scale() const { return 1.0; }
  // the bound a derived style puts on the step dt_max starting now (a full sync)
  virtual double bound_full_step(double dt) { return dt; }
  // the sub-step from the present tick to `next` is planned / done
  virtual void substep_planned(IntTime, IntTime) {}
  virtual void substep_done() {}
  // the run reached the end time (at a setup: it is already there)
  virtual void report_end(bool at_setup);
  // whether the present time is the end of the run (with tend: at tend)
  virtual bool at_end() const;
  // what a derived style adds to the global state of restart files
  virtual void save_extra(std::vector<double> &) const {}
  virtual void restore_extra(const char *) {}

  double time_at(IntTime n) const { return t0 + SPHDI::TimeBins::time_of(n, dt_max); }
  double time_span(IntTime lo, IntTime hi) const
  {
    return SPHDI::TimeBins::time_of(hi - lo, dt_max);
  }
  IntTime now_tick() const { return now; }
  IntTime next_tick() const { return next; }
  bool lands_on_end() const { return landing; }

  // the keywords' values
  double cfl;           // Courant number of the CFL limit (0: none)
  double accel_eta;     // ETA of the acceleration limit (0: none)
  double dtmax_user;    // largest dt_max (0: none)
  bool has_tend;        // the run ends at tend (the end of a derived style)
  double tend;
  int max_bin;    // the deepest bin (0: one step for all)
  int levels;     // the limiter: neighbors within this many bins (-1: no limiter)
  // how the limiter finds its bounds: the particles that can bound a neighbor push
  // their bound to their neighbors (PUSH), or every particle gathers the bins of its
  // neighbors, repeated until none changes (GATHER, the reference); the same bins
  enum LimiterPass { PUSH, GATHER };
  LimiterPass limiter_pass;
  bool active_forces;    // forces for the active particles only
  bool kspace_sync;      // the kspace force computed here at the full synchronisations only

  FixDISPHH *fix_h;      // the gas's fix disph/h (nullptr: no gas, no CFL limit)
  double **softening;    // of the gravity pair style (nullptr: none)

 private:
  SPHDI::TimeBins bins;
  // the timeline: tick 0 at time t0, TICKS ticks per dt_max; a full synchronisation
  // (every particle at the end of its step) at every multiple of TICKS, where the
  // timeline starts again at 0 and dt_max is chosen anew
  double t0, dt_max;
  IntTime now, next;    // the present tick and the end of the sub-step planned from it
  bool started;         // the state exists (a first setup or a restart made it)
  bool landing;         // the full step planned ends on tend
  bool stopped_run;     // this fix ended the run through the timeout flag
  double updates, substeps, wakeups;    // over the fix's life (restart files keep them)
  double too_deep_run;                  // particle-steps clamped to the deepest bin, this run
  int deepest;                          // the deepest bin occupied
  double **state;                       // per atom, NSTATE columns
  int grown = 0;                        // rows of state allocated (the new ones are zeroed)
  std::vector<double> wanted;           // dt each synchronised particle wants
  bool callbacks;                       // the atom callbacks are registered
  // the limiter's bins of owned and ghost atoms (at least the bin of each), and the
  // owned atoms whose bound is still to be pushed to their neighbors
  std::vector<int> limited;
  std::vector<int> to_push;
  // kspace sync: the kspace force at the present positions (state FLONG)
  void long_range_force();
  void long_range_kick(IntTime lo, IntTime hi);

  void start_state();
  void schedule();
  void choose_full_step();
  double wanted_step(int i) const;
  void limit_neighbors();
  void limit_by_gathering();
  void limit_by_pushing();
  void wake(int i, int k);
  void set_dt(double dt);
  void energies_at_end();
  void thermo_at_end();
  void stop_run();
  double mass(int i) const;
  // the factors of this sub-step, computed once per distinct interval
  struct Factor {
    IntTime lo, hi;
    double value;
  };
  std::vector<Factor> kick_cache;
  double kick(IntTime lo, IntTime hi);
};

}    // namespace LAMMPS_NS

#  endif
#endif
