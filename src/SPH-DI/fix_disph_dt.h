/* -*- c++ -*- SPH-DI fix disph/dt: global time step from the CFL condition
   dt = CFL * min_i 2 h_i / v_sig,i, applied like fix dt/reset. */
#ifdef FIX_CLASS
// clang-format off
FixStyle(disph/dt,FixDISPHDt);
// clang-format on
#else

#  ifndef SPHDI_FIX_DISPH_DT_H
#    define SPHDI_FIX_DISPH_DT_H

#    include "fix.h"

namespace LAMMPS_NS {

class FixDISPHH;

class FixDISPHDt : public Fix {
 public:
  FixDISPHDt(class LAMMPS *, int, char **);
  int setmask() override;
  void init() override;
  void setup(int) override;
  void end_of_step() override;
  void post_run() override;
  double compute_scalar() override;

 private:
  double cfl, dtmin, dtmax;
  double accel_eta;      // > 0: also dt_i = accel_eta sqrt(h_soft,i / |a_i|)
  double **softening;    // per type pair, from the gravity pair style (extract "softening")
  double laststep_dt;
  bool land_on_dumps;    // shorten steps to end on the output times of time-based dumps
  bool has_tend;         // shorten steps to end on tend, and stop the run there
  double tend;
  bool stopped;    // this fix ended the run (the timeout it forced is undone after it)
  FixDISPHH *fix_h;

  double current_time() const;
  double land_on_next_time(double dt, double now) const;
};

}    // namespace LAMMPS_NS

#  endif
#endif
