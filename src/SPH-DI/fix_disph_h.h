/* -*- c++ -*- SPH-DI fix disph/h: per-particle smoothing lengths and SPH sums.

   Before every force evaluation it solves, for each particle, the constraint
   V_D (2 h_i)^D yt_i / xt_i = NNGB for h_i (Newton-Raphson, bracketed bisection
   fallback) and computes at that h_i the sums y_i, yt_i, their h-derivatives, the
   grad-h factor A_i, div v and curl v (for the Balsara switch) and optionally the
   signal velocity. h, y, A (and the switch) are then sent to ghost atoms so that
   pair disph can use them for both members of every pair.
*/
#ifdef FIX_CLASS
// clang-format off
FixStyle(disph/h,FixDISPHH);
// clang-format on
#else

#  ifndef SPHDI_FIX_DISPH_H_H
#    define SPHDI_FIX_DISPH_H_H

#    include "atom.h"
#    include "fix.h"
#    include "sphdi_density.h"
#    include "sphdi_kernel.h"
#    include "sphdi_neighbors.h"

#    include <vector>

namespace LAMMPS_NS {

class PairDISPH;

class FixDISPHH : public Fix {
 public:
  FixDISPHH(class LAMMPS *, int, char **);
  ~FixDISPHH() override;
  int setmask() override;
  void init() override;
  void setup_pre_force(int) override;
  void setup_pre_reverse(int, int) override;
  void end_of_step() override;
  void setup_pre_exchange() override;
  void pre_exchange() override;
  void pre_force(int) override;
  void min_pre_force(int) override;
  void post_run() override;
  double compute_vector(int) override;
  // the elements of the global vector (f_ID[k + 1] is element k; doc/fix_disph_h.rst)
  enum VectorElement {
    MEAN_ITERATIONS,     // evaluations of N(h) per particle in the most recent solve
    NONCONVERGED_RUN,    // solves that did not converge in this run
    H_SMALLEST,
    H_LARGEST,
    H_CAP,
    LIST_ENTRIES,         // neighbor-list entries per particle
    INTERACTING_PAIRS,    // pairs inside max(2h_i, 2h_j) per particle
    LIST_SECONDS,
    SOLVE_SECONDS,
    CLAMPED_NOW,    // particles held at hcap in the most recent solve
    CLAMPED_RUN,
    KAPPA_LARGEST,    // largest 1/(n dV) in the most recent solve
    LIST_BUILDS,      // builds of the neighbor list in this run
    LIST_ROWS,        // rows of the neighbor list searched in this run
    VECTOR_LENGTH
  };

  void grow_arrays(int) override;
  void set_arrays(int) override;
  void copy_arrays(int, int, int) override;
  int pack_exchange(int, double *) override;
  int unpack_exchange(int, double *) override;
  int pack_restart(int, double *) override;
  void unpack_restart(int, int) override;
  int size_restart(int) override;
  int maxsize_restart() override;
  int pack_forward_comm(int, int *, double *, int, int *) override;
  void unpack_forward_comm(int, int, double *) override;
  double memory_usage() override;

  // called by pair disph while it initialises: estimate the h not yet set and
  // derive this run's smoothing-length limit, then read the cutoff it gives
  void start_run_limit();
  double neighbor_cutoff() const;
  // called by fix disph/dt: also compute the per-particle signal velocity
  void request_signal_velocity() { want_signal_velocity = 1; }
  // the Courant limit min_i C 2h_i/v_sig,i over this rank's particles for the Courant
  // number C (fix disph/dt's step: C = CFL); NO_COURANT_LIMIT where no particle has a
  // signal velocity
  static constexpr double NO_COURANT_LIMIT = 1.0e300;
  double local_courant_limit(int nlocal, double courant_number = 1.0) const;
  // the Courant limit C 2h_i/v_sig,i of one particle (fix disph/kdk's step of each
  // particle), physical in a comoving run; NO_COURANT_LIMIT without a signal velocity
  double courant_limit(int i, double courant_number = 1.0) const;

  // per-particle results (owned atoms; h, alpha, y, grad_h_factor, balsara, the
  // weights and the sound speed also on ghosts: the arrays of owned atoms only are
  // not sized for the ghosts, which in a narrow periodic box outnumber them)
  double *h;          // smoothing length (persistent, migrates, restart)
  double *dlnh_dt;    // d ln h/dt the constraint gives along the flow at the
                      // last solve (persistent, migrates; recomputed by the
                      // setup of every run)
  // the rest of the history the prediction extrapolates (SPHDI::RateHistory; per
  // owned atom, persistent, migrates; a continued run takes it from the saved
  // state): the divided differences of the rates of the last three solves, the time
  // between the last two, the time since the last one (at the end of this step) and
  // the last solve's Newton step past its accepted h
  enum { HISTORY_D1, HISTORY_D2, HISTORY_SPAN, HISTORY_ELAPSED, HISTORY_NEWTON, NHISTORY };
  // the Newton step is taken where |N - NNGB| >= this fraction of tol NNGB: smaller
  // residuals add nothing to the prediction's error, and a gas that nothing moves
  // keeps its h exactly (the step would move it by round-off, differently on
  // different ranks)
  static constexpr double NEWTON_STEP_RESIDUAL = 0.1;
  double **history;
  std::vector<double> rate_now;    // d ln h/dt of this step's solve (per owned atom)
  SPHDI::RateHistory rate_history(int i) const
  {
    SPHDI::RateHistory r;
    r.rate = dlnh_dt[i];
    r.d1   = history[i][HISTORY_D1];
    r.d2   = history[i][HISTORY_D2];
    r.span = history[i][HISTORY_SPAN];
    return r;
  }
  void advance_history(int nlocal, bool in_setup);
  double *alpha;        // alpha_i of a time-dependent viscosity switch
                        // (persistent, migrates, restart; ALPHA_UNSET until
                        // the first solve; also on ghosts)
  double *divv_prev;    // div v of the last solve (persistent, migrates;
                        // recomputed by the setup of every run)
  static constexpr double ALPHA_UNSET = -1.0;
  double *y;                  // y_i = sum_j x_j W_ij(h_i): rho (ssph) or P (disph)
  double *grad_h_factor;      // A_i
  double *balsara;            // Balsara switch B_i (only with switch balsara)
  double *yt;                 // yt_i = sum_j xt_j W_ij(h_i): rho (ssph) or n (disph)
  double *number_density;     // n_i = sum_j W_ij(h_i)
  double *divv, *curlv;       // SPH estimates of div v and |curl v|
  double *signal_velocity;    // max_j v_sig,ij (only if requested)
  double *neighbors;          // number of other particles inside 2 h_i
  double *x_weight;           // x_j of the sums (owned and ghost atoms)
  double *xt_weight;          // xt_j of the sums (owned and ghost atoms)
  double *sound_speed;        // c_j (owned and ghost atoms)

  // the state of the last step, written to restart files and kept between runs: a
  // run that starts from it unchanged evaluates its first forces with what the
  // earlier run's last force evaluation used, the velocity estimates vest (fix sph
  // sets vest = v at a setup) and the half-step esph of fix sph, so it continues
  // that run to round-off. Per atom: unwrapped x, v, esph, vest, the esph of the
  // force evaluation, the history of the rate of h but the rate itself (the setup
  // recomputes it) and a flag
  enum {
    SAVED_X       = 0,
    SAVED_V       = 3,
    SAVED_E       = 6,
    SAVED_VEST    = 7,
    SAVED_EFORCE  = 10,
    SAVED_D1      = 11,
    SAVED_FLAG    = 12,
    SAVED_D2      = 13,    // (after the flag: files of earlier versions end at it)
    SAVED_SPAN    = 14,
    SAVED_ELAPSED = 15,
    NSAVED        = 16
  };
  // values per atom in an exchange (before the saved state) and in a restart file
  // (that of the version before the history: h, 13 saved values and alpha)
  enum { NEXCHANGE = 5 + NHISTORY, NRESTART = 3 + NSAVED, NRESTART_BEFORE_HISTORY = 16 };
  double **saved;
  // during the setup of such a run esph holds the half-step value: the end-of-step one
  bool setup_continues() const { return continuing; }
  double end_of_step_esph(int i) const { return saved[i][SAVED_E]; }

  // the gas: the atoms of the fix's group, the only ones the support list, the sums,
  // the h solve and the checks see (other atoms, e.g. dark matter, feel gravity only)
  bool is_gas(int i) const { return all_gas || (atom->mask[i] & groupbit); }
  bigint gas_count() const { return ngas; }
  // is_gas with its operands held in registers, for the loops over atoms
  struct GasTest {
    const int *mask;    // nullptr: every atom is gas
    int bit;
    bool operator()(int i) const { return !mask || (mask[i] & bit); }
  };
  GasTest gas_test() const { return {all_gas ? nullptr : atom->mask, groupbit}; }

  // pairs (i owned, j any) of gas atoms with r < max(2h_i, 2h_j), plus margins. With
  // fix disph/kdk forces active the list searches a row only when it is asked for (the
  // active particles' at each solve): a reader of other rows asks for them first
  const SPHDI::SupportNeighborList &support_neighbors() const { return support_list; }
  void support_rows(const int *atoms, int n);    // these owned atoms' rows
  void support_rows_all();                       // every owned atom's
  void count_interacting(bigint n) { interacting_pairs = n; }

 private:
  double nngb;    // target neighbor measure NNGB
  double tol;     // relative tolerance on the neighbor measure
  double hmin, hmax_user, hgrow;
  int maxiter;
  bool predict  = true;     // start the solve from h predicted along the flow (predict_h)
  bool all_rows = false;    // forces active: every row of the list at its build (the reference)
  double maxfail;           // fraction of non-converged solves that stops the run
  double cflcheck;          // warn when dt > cflcheck x the Courant limit (0: no check)
  bigint cfl_violations = 0;
  bool overflow_clamp   = false;    // a particle that needs h > hcap keeps hcap (else: error)
  double kappamax       = 100.0;    // warn when a DISPH 1/(n dV) exceeds it
  double hcap;                      // largest h the ghost atoms cover now (support 2 hcap)
  double hperiodic     = 0.0;       // largest hcap a periodic box allows (0: no periodic dimension)
  double user_cutghost = 0.0;       // comm_modify cutoff of the user, restored at the next run
  double cutghost_set  = -1.0;      // the communication cutoff this fix set last
  double hmax_now      = 0.0;       // largest h of the most recent solve
  bigint limit_growths = 0;         // ghost-cutoff growths in this run
  bigint immediate_growths = 0;     // of which needed a reneighbor inside a force evaluation
  bigint list_builds       = 0;     // builds of the support list in this run
  bigint list_rows         = 0;     // rows of it searched in this run
  double iterations_run    = 0.0;    // sum over the run's solves of the mean iterations
  bigint solves_run        = 0;      // solves in this run
  double iterations_setup  = 0.0;    // of those the setups' solves (from the given h)
  bigint solves_setup      = 0;
  int want_signal_velocity;
  int comm_mode;
  bool lattice_checked = false;    // the perfect-lattice warning is given at the first setup

  PairDISPH *pair;
  class FixDISPHKDK *integrator;    // with forces active: solve its active particles only
  int nmax_step;             // allocated length of the per-step arrays of owned and ghost atoms
  int nowned_step = 0;       // and of those of owned atoms only
  int nmax_owned  = 0;       // allocated length of the persistent arrays of owned atoms only
  void grow_owned(int n);    // to hold atoms [0, n)
  bool all_gas;              // group all: no atom is filtered out
  bigint ngas = 0;           // atoms in the group, counted at init
  const int *gas_mask() const { return all_gas ? nullptr : atom->mask; }
  void check_gas_types();
  void clear_non_gas(int nlocal);

  // the variable-support neighbor list, rebuilt when LAMMPS reneighbors or when it
  // may miss a pair (the particles moved, the supports grew: list_expired)
  SPHDI::SupportNeighborList support_list;
  bigint list_ncalls;          // neighbor->ncalls at the last rebuild
  double list_margin;          // the list radius at a build: 2h (1 + list_margin)
  bigint interacting_pairs;    // pairs inside max(2h_i, 2h_j) at the last force pass
  // of the particle being solved, one per thread (buffers kept between the solves)
  std::vector<SPHDI::Candidates> thread_candidates;
  int solve_threads(int nlocal) const;

  // a condition counted over a run: warned once at its first occurrence, the
  // total reported at the end of the run
  struct RunCount {
    const char *what;    // "<total> <what> in this run"
    bigint total = 0;
    bool warned  = false;
    void reset()
    {
      total  = 0;
      warned = false;
    }
  };
  template <typename Message> void count_in_run(RunCount &count, bigint n, Message first_warning);

  // run statistics
  RunCount nonconverged_run{"particle smoothing-length solves did not converge"};
  RunCount clamped_run{"particle-steps were held at the smoothing-length limit (overflow clamp)"};
  RunCount illconditioned_run{"particle-steps had a DISPH 1/(n dV) above kappamax"};
  bigint clamped_now = 0;      // particles held at hcap in the most recent solve
  double kappa_now   = 0.0;    // largest 1/(n dV) of the most recent solve
  double mean_iterations;
  double list_seconds, solve_seconds;    // time spent building the list and solving, this run

  void compute_sums();
  void predict_h(int nlocal);
  // the local parts are computed with each solve pass and reduced with its counts
  void local_conditioning(int nlocal, double &kappa_max, bigint &above) const;
  void check_time_step(double global_limit);
  void check_conditioning(double kappa_max, bigint above);
  [[noreturn]] void overflow_error(bigint count, double h_needed);
  bool limit_can_grow() const;
  void grow_limit(double h_needed);
  void reneighbor_now();
  void compute_weights(int nall);
  void build_list(int nlocal, int nall);
  void build_active_rows(int nlocal);
  std::vector<int> row_atoms;    // scratch of build_active_rows
  void advance_alpha(int nlocal, bool in_setup);
  // values per gas atom sent to the ghosts after the solve: h, y, A (the Balsara
  // factor, alpha)
  int sums_per_atom() const;
  // what every solve of one pass over the particles shares
  struct SolvePass {
    SPHDI::SmoothingTarget target;
    SPHDI::SumWeights weights;
    bool velocity_needed;             // div v, curl v, the signal velocity or the rate of h
    bool in_setup;                    // the solve of a setup or a minimisation: no prediction
    double max_displacement = 0.0;    // of any atom since the list was built
  };
  bool list_expired(int nlocal, double &max_displacement) const;
  double list_complete_radius(int i, double max_displacement) const;
  class ListCandidates;
  SPHDI::SmoothingSolution solve_h(int i, const SolvePass &pass, ListCandidates &source,
                                   SPHDI::Candidates &candidates);
  template <SPHDI::KernelType T, bool TC92, bool SWITCH>
  double velocity_terms(int i, SPHDI::Candidates &cand);
  void check_particle_state();
  void grow_step_arrays();
  void save_state();
  bool state_unchanged() const;
  bool continuing = false;    // this setup continues the saved state (until its forces are done)
  double initial_guess(int i, double mean_number_density) const;
  void initialise_unset_h();
};

}    // namespace LAMMPS_NS

#  endif
#endif
