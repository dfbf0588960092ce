/* -*- c++ -*- SPH-DI fix disph/cosmo: kick-drift-kick integrator of an expanding
   periodic box in comoving coordinates, used instead of fix sph.

   Positions are comoving (the LAMMPS box does not change), atom->v holds the
   peculiar velocity v = a dx/dt, esph = m u_c with u_c = a^(3(gamma-1)) u the
   comoving specific energy; the step is advanced in the canonical momentum
   w = a v = a^2 dx/dt with the exact drift factor int dt/a^2 and kick factor int dt/a
   of the background cosmology (sphdi_cosmology.h), hydro terms scaled to their own
   factors through SPHDI::ComovingFactors. The LAMMPS time is the cosmic time since
   the big bang; the fix sets the time step itself (max Delta ln a, CFL) and stops
   the run at the end scale factor. See doc/fix_disph_cosmo.rst. */
#ifdef FIX_CLASS
// clang-format off
FixStyle(disph/cosmo,FixDISPHCosmo);
// clang-format on
#else

#  ifndef SPHDI_FIX_DISPH_COSMO_H
#    define SPHDI_FIX_DISPH_COSMO_H

#    include "fix.h"
#    include "sphdi_cosmology.h"

#    include <memory>
#    include <vector>

namespace LAMMPS_NS {

class FixDISPHH;

class FixDISPHCosmo : public Fix {
 public:
  FixDISPHCosmo(class LAMMPS *, int, char **);
  ~FixDISPHCosmo() override;
  int setmask() override;
  void init() override;
  void setup(int) override;
  void initial_integrate(int) override;
  void final_integrate() override;
  void end_of_step() override;
  void post_run() override;
  double compute_scalar() override;
  double compute_vector(int) override;
  void *extract(const char *, int &) override;
  void write_restart(FILE *) override;
  void restart(char *) override;
  void grow_arrays(int) override;
  void copy_arrays(int, int, int) override;
  int pack_exchange(int, double *) override;
  int unpack_exchange(int, double *) override;

 private:
  std::unique_ptr<SPHDI::Cosmology> cosmo;
  double H0, omega_m, omega_lambda, omega_r;
  double a_begin, a_end;
  double dlna_max;     // largest change of ln a per step
  double cfl;          // Courant number of the physical CFL limit (0: none)
  double accel_eta;    // ETA of the acceleration limit (0: none)
  double soft_max;     // largest physical gravitational softening (0: none)
  double gamma;        // the one adiabatic index of the gas

  // the state at the start of the step and the step planned from it
  double a_now, t_now;
  double a_half, a_next, t_next;
  double kick_first, kick_second, drift;    // int dt/a, int dt/a, int dt/a^2
  double dlna_last;
  bool reached_end;
  bool stopped_run;    // this fix ended the run through the timeout flag
  SPHDI::ComovingFactors factors;

  FixDISPHH *fix_h;
  double **softening;                        // of the gravity pair style (nullptr: none)
  std::vector<double> softening_comoving;    // the values given, per type pair
  double *desph_prev;                        // desph of the first half kick, per atom

  double scale_factor_keyword(const char *kind, const char *value, const char *keyword);
  void check_consistency();
  double choose_dt();
  void plan_step(double dt);
  void set_force_factors(double a_force, double a_lo, double a_hi);
  void set_dt(double dt);
  void stop_run();
  void thermo_at_end();
  void schedule_step();    // choose_dt, plan_step, set_dt (and thermo_at_end) of the coming step
};

}    // namespace LAMMPS_NS

#  endif
#endif
