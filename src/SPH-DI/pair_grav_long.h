/* -*- c++ -*- SPH-DI pair style grav/long: the short-range part of softened
   Newtonian gravity whose long-range part is computed by an unmodified LAMMPS
   kspace solver (ewald or pppm for periodic boxes, msm for isolated systems).

   Gravity is Coulomb with the sign flipped. grav/long
   - sets the charge of every atom from its mass, q_i = m_i sqrt(G / qqrd2e), right
     before the kspace style reads the charges (kspace init asks the pair style for
     "cut_coul" first), and stops if an atom carries a different, user-set charge;
   - sets the kspace style's energy/force prefactor "scale" (the one fix adapt's
     kspace keyword changes) to -1, so that like "charges" attract;
   - subtracts the solver's long-range part of 1/r (erf(g r)/r for Ewald/PPPM, the
     MSM smoothing gamma(r/a)/a for MSM) from the spline-softened 1/r in real space.
   See doc/pair_grav_long.rst. */
#ifdef PAIR_CLASS
// clang-format off
PairStyle(grav/long,PairGravLong);
// clang-format on
#else

#  ifndef SPHDI_PAIR_GRAV_LONG_H
#    define SPHDI_PAIR_GRAV_LONG_H

#    include "pair_grav_cut.h"

namespace LAMMPS_NS {

class PairGravLong : public PairGravCut {
 public:
  PairGravLong(class LAMMPS *);
  void compute(int, int) override;
  void settings(int, char **) override;
  void init_style() override;
  double init_one(int, int) override;
  void *extract(const char *, int &) override;
  void read_restart_settings(FILE *) override;
  void finish() override;

 private:
  enum class Split { EWALD, MSM };
  Split split;
  double cut_coul;
  double g_ewald;
  double msm_dgamma0;        // lim_{rho->0} gamma'(rho)/rho of the MSM smoothing
  double assigned_factor;    // sqrt(G/qqrd2e) of the charges this style last set (0: none)
  double *kspace_scale;      // the kspace style's prefactor, held at -1
  // wall time of the short-range force in this run: LAMMPS' timer puts the
  // sub-styles of pair hybrid into one "Pair" line
  double compute_seconds;
  bigint compute_calls;

  double charge_factor() const;
  void prepare_kspace();
  tagint scan_charges(bool assign, double &q_found, double &q_expected);
  void check_charges();
  void check_no_charge_styles();

 protected:
  // short-range remainder (softened minus long-range part) of 1/r and of 1/r^3
  void pair_kernels(double r, double h, double &s, double &k) const override;
};

}    // namespace LAMMPS_NS

#  endif
#endif
