/* -*- c++ -*- SPH-DI pair style disph: equation of motion and energy equation of
   the general Lagrangian SPH formulation (Hopkins 2013), either standard grad-h SPH
   (ssph) or density-independent SPH (disph), with Monaghan (1997) artificial
   viscosity. Smoothing lengths and the SPH sums come from fix disph/h. */
#ifdef PAIR_CLASS
// clang-format off
PairStyle(disph,PairDISPH);
// clang-format on
#else

#  ifndef SPHDI_PAIR_DISPH_H
#    define SPHDI_PAIR_DISPH_H

#    include "atom.h"
#    include "pair.h"
#    include "sphdi_conduction.h"
#    include "sphdi_cosmology.h"
#    include "sphdi_formulation.h"
#    include "sphdi_kernel.h"
#    include "sphdi_units.h"
#    include "sphdi_viscosity.h"

#    include <memory>
#    include <string>
#    include <vector>

namespace LAMMPS_NS {

class FixDISPHH;

class PairDISPH : public Pair {
 public:
  PairDISPH(class LAMMPS *);
  ~PairDISPH() override;
  void compute(int, int) override;
  void settings(int, char **) override;
  void coeff(int, char **) override;
  void init_style() override;
  double init_one(int, int) override;
  void write_restart_settings(FILE *) override;
  void read_restart_settings(FILE *) override;
  void write_restart(FILE *) override;
  void read_restart(FILE *) override;
  void *extract(const char *, int &) override;
  double memory_usage() override;

  // read by fix disph/h and compute disph/atom
  const SPHDI::Scheme &scheme() const { return scheme_; }
  const SPHDI::Kernel &kernel() const { return *kernel_; }
  const SPHDI::Viscosity &viscosity() const { return viscosity_; }
  const SPHDI::Conduction &conduction() const { return conduction_; }
  const SPHDI::Units &units() const { return units_; }
  double gamma_of(int type) const { return gamma[type]; }
  // the gas types: those given a coefficient (under hybrid/overlay not all need one)
  bool is_gas_type(int type) const { return allocated && setflag[type][type]; }
  // the a-factors of a comoving run (fix disph/cosmo), the identity otherwise
  const SPHDI::ComovingFactors &comoving() const { return comoving_ ? *comoving_ : static_factors; }
  double mass_of(int i) const
  {
    return atom->rmass_flag ? atom->rmass[i] : atom->mass[atom->type[i]];
  }

 private:
  SPHDI::Scheme scheme_;
  SPHDI::KernelType kernel_type;
  int gradient_tc92;    // 1 = Thomas & Couchman gradient (cubic only)
  SPHDI::Viscosity viscosity_;
  SPHDI::Conduction conduction_;            // artificial conduction of u (off by default)
  SPHDI::Units units_;                      // of the unit style, set at init
  int energy_fixed;                         // 1 = energy fixed: desph = 0, esph stays constant
  double exponent_contrast;                 // exponent auto C: C (> 1), 0 = the exponent as given
  bool exponent_resolved;                   // exponent auto: k chosen at the first run, kept after
  std::string double_integration_warned;    // the last such warning, not repeated
  std::unique_ptr<SPHDI::Kernel> kernel_;
  double *gamma;        // per type, 1..ntypes
  double cut_global;    // 2 hmax from fix disph/h
  FixDISPHH *fix_h;
  const class FixDISPHKDK *integrator;    // with forces active: the active particles only
  std::vector<char> active_flags;         // of the owned atoms, this force evaluation
  std::vector<char> term_flags;     // forces active: the atoms whose per-particle terms are read
  bool energy_predicted = false;    // the integrator predicts esph to the end of the step
  const SPHDI::ComovingFactors *comoving_;    // of fix disph/cosmo, nullptr without
  static const SPHDI::ComovingFactors static_factors;

  // per-particle terms of the pair sums (owned and ghost atoms), refreshed each step
  int nmax;
  double *qw;                            // x_i P_i / y_i^2
  double *rhow;                          // mass density
  double *hinvw;                         // 1 / h
  double *gnormw;                        // sigma / h^(D+1): dW/dr = gnorm * dw(r/h)
  double *massw;                         // mass (rmass or the type's)
  double *alphaw, *balsaraw;             // alpha_i and B_i of alpha_ij (constants where fixed)
  std::vector<double> cond_u, cond_p;    // u and P for the conduction (when it is on)
  // threads 1.. of the pair loop add their forces and energy rates on owned atoms
  // here (3 + 1 per atom), thread 0 adds them to f and desph; summed after the loop
  std::vector<std::vector<double>> thread_rates;
  // what one thread's share of the pairs returns: its interacting pairs, the virial
  // it tallied, the first atom with a non-finite result (-1: none)
  struct PairShare {
    bigint interacting = 0;
    double virial[6]   = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
    int bad_atom       = -1;
  };

  void allocate();
  void set_gamma(int ilo, int ihi, double value);
  double read_gamma_file(const char *file);
  int parse_switch(int narg, char **arg, int iarg);
  void particle_terms(int nall);
  void flag_active(int nall);
  void check_time_integration();
  void resolve_exponent();
  int pair_threads() const;
  template <SPHDI::KernelType T, bool TC92, bool EVFLAG, bool COSMO>
  void pair_loop(int ibegin, int iend, double *fout, double *deout, PairShare &share);
  template <SPHDI::KernelType T, bool TC92, bool EVFLAG, bool COSMO> bigint pair_loops();
};

}    // namespace LAMMPS_NS

#  endif
#endif
