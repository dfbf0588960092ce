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

#    include "fix_disph_kdk.h"
#    include "sphdi_cosmology.h"

#    include <map>
#    include <memory>
#    include <vector>

namespace LAMMPS_NS {

class FixDISPHCosmo : public FixDISPHKDK {
 public:
  FixDISPHCosmo(class LAMMPS *, int, char **);
  void init() override;
  double compute_scalar() override;
  double compute_vector(int) override;
  void *extract(const char *, int &) override;

 protected:
  // the kick-drift-kick of fix disph/kdk with the factors of the expanding background
  double kick_factor(IntTime lo, IntTime hi) override;
  double drift_factor(IntTime lo, IntTime hi) override;
  double velocity_scale(IntTime n) override { return scale_factor_at(n); }
  double acceleration_scale() const override { return a_now * a_now * a_now; }
  double bound_full_step(double dt) override;
  void substep_planned(IntTime now, IntTime next) override;
  void substep_done() override;
  void report_end(bool at_setup) override;
  bool at_end() const override;
  void save_extra(std::vector<double> &) const override;
  void restore_extra(const char *) override;

 private:
  std::unique_ptr<SPHDI::Cosmology> cosmo;
  double H0, omega_m, omega_lambda, omega_r;
  double a_begin, a_end;
  double dlna_max;    // largest change of ln a per step
  double soft_max;    // largest physical gravitational softening (0: none)
  double gamma;       // the one adiabatic index of the gas

  double a_now;        // the scale factor of the present tick
  double a_next;       // of the end of the planned sub-step
  double dlna_last;    // Delta ln a of the last step
  SPHDI::ComovingFactors factors;
  std::map<double, double> scale_factors;    // a(t) of the times of this sub-step

  std::vector<double> softening_comoving;    // the values given, per type pair

  double scale_factor_keyword(const char *kind, const char *value, const char *keyword);
  double scale_factor_at(IntTime n);
  void check_consistency();
  void set_force_factors(double a_force, double a_lo, double a_hi);
};

}    // namespace LAMMPS_NS

#  endif
#endif
