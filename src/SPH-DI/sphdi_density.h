/* SPH-DI density unit: the smoothing length of one particle and its SPH sums.

   Given the candidate neighbors of particle i (their distances r_j and constraint
   weights xt_j; the volume weights x_j are read through the candidates' indices),
   the kernel and the target, it solves

       N(h) = V_D (2h)^D yt_i(h) / xt_i = NNGB,   yt_i(h) = sum_j xt_j W(r_ij, h)

   for h_i by Newton-Raphson, bracketed, with bisection where Newton leaves the
   bracket (N(h) is non-decreasing in h), within [hmin, hcap], and returns h_i with
   the sums at it: n_i = sum_j W_ij, y_i = sum_j x_j W_ij, yt_i, dyt_i/dh_i and the
   grad-h factor A_i (sphdi_formulation.h). The formulation enters through the
   weights x_j, xt_j (Scheme::volume_weight and constraint_weight) and through A_i.

   Nothing here knows LAMMPS: fix disph/h gathers the candidates from its neighbor
   list, calls solve_smoothing_length for each particle and stores the result.
*/
#ifndef SPHDI_DENSITY_H
#define SPHDI_DENSITY_H

#include "sphdi_kernel.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace SPHDI {

// the candidate neighbors of one particle: those within `radius` of it (self excluded)
struct Candidates {
  std::vector<int> index;      // the caller's index of each candidate (into the weight arrays)
  std::vector<double> r;       // its distance
  std::vector<double> xt;      // its constraint weight xt_j (contiguous for the solve's loop)
  std::vector<double> work;    // one value per candidate for the caller's own passes
  int count     = 0;
  double radius = 0.0;    // every neighbor closer than this is a candidate

  void reserve(int n)
  {
    if (static_cast<int>(index.size()) >= n) return;
    index.resize(n);
    r.resize(n);
    xt.resize(n);
    work.resize(n);
  }
};

// where candidates come from: gather(radius, out) fills `out` with every neighbor
// closer than radius. The solve asks for more when an iterate's support 2h
// reaches beyond the radius the candidates were gathered within
class CandidateSource {
 public:
  virtual void gather(double radius, Candidates &out) = 0;

 protected:
  ~CandidateSource() = default;
};

// what the constraint asks for, and the interval h is held in
struct SmoothingTarget {
  double nngb;    // the neighbor measure N(h) aims at
  double tol;     // |N - NNGB| <= tol NNGB
  double hmin;    // floor (0: none)
  double hcap;    // cap: the largest h the candidates can cover
  int maxiter;    // evaluations of N(h) at most
};

// the per-atom weights of the sums, indexed by Candidates::index
struct SumWeights {
  const double *x;     // x_j of y = sum_j x_j W_ij
  const double *xt;    // xt_j of yt = sum_j xt_j W_ij
};

// the SPH sums of particle i at h
struct ParticleSums {
  double number_density = 0.0;    // n_i = sum_j W_ij (self included)
  double y              = 0.0;    // sum_j x_j W_ij
  double yt             = 0.0;    // sum_j xt_j W_ij
  double grad_h_factor  = 0.0;    // A_i
  double neighbors      = 0.0;    // candidates inside 2h (self excluded)
  double measure        = 0.0;    // N(h) = V_D (2h)^D yt / xt_i
  double dmeasure       = 0.0;    // dN/dh
};

enum class SmoothingStatus {
  CONVERGED,        // |N - NNGB| <= tol NNGB
  FLOOR,            // held at hmin with N > NNGB
  CAP,              // N(hcap) < NNGB: held at hcap
  NOT_CONVERGED,    // maxiter evaluations without meeting the tolerance
};

struct SmoothingSolution {
  double h               = 0.0;
  SmoothingStatus status = SmoothingStatus::NOT_CONVERGED;
  int evaluations        = 0;      // of N(h), the full sums at the starting h included
  double residual        = 0.0;    // N - NNGB at the last evaluation
  double h_needed        = 0.0;    // with CAP: the h N ~ h^D extrapolates to (else 0)
  ParticleSums sums;               // at h (A_i = 0 where h is held at the floor or the cap)
};

// the sums of particle i (weights x_i, xt_i) at h over the first `count` candidates
ParticleSums particle_sums(const Kernel &kernel, double h, double x_i, double xt_i,
                           const Candidates &cand, const SumWeights &weights);

// the solve from h_start; `cand` holds the candidates within some radius already
// (the source is asked for more, up to the support of hcap, when needed)
SmoothingSolution solve_smoothing_length(const Kernel &kernel, const SmoothingTarget &target,
                                         double h_start, double x_i, double xt_i,
                                         CandidateSource &source, Candidates &cand,
                                         const SumWeights &weights);

/* d ln h/dt along the flow: N(h, t) stays NNGB, so dh/dt = -(dN/dt)/(dN/dh) with
   dN/dt = N (dyt/dt)/yt at fixed h. dyt_dt: sum_j xt_j dW_ij/dt at fixed h. A held
   h (floor, cap, not converged) has no rate */
inline double flow_rate_of_log_h(const SmoothingSolution &s, double nngb, double dyt_dt)
{
  if (s.status != SmoothingStatus::CONVERGED || !(s.sums.dmeasure > 0.0)) return 0.0;
  return -(s.residual + nngb) * dyt_dt / (s.sums.yt * s.sums.dmeasure * s.h);
}

/* the history of d ln h/dt that the next solves start from: the rate r of the
   particle's last solve, the divided differences of the rates of its last three
   solves, d1 = [r_n, r_n-1] and d2 = [r_n, r_n-1, r_n-2], and the time between its
   last two solves (span; 0 while it has no earlier solve, which also leaves d2 at
   0). The rate of the quadratic through the three, s after the last solve,

       r(s) = r + d1 s + d2 s (s + span),

   is ln h's rate to second order in the steps; its integral (log_h_change) is the
   change of ln h to third order, a step of the Adams-Bashforth method of order 3
   with the particle's own step lengths */
struct RateHistory {
  double rate = 0.0;
  double d1   = 0.0;
  double d2   = 0.0;
  double span = 0.0;

  // ln h(t_n + s) - ln h(t_n): the integral of r over [0, s]
  double log_h_change(double s) const
  {
    return s * (rate + s * (0.5 * d1 + d2 * (s / 3.0 + 0.5 * span)));
  }
  // after a solve `elapsed` after the last one that gave the rate `new_rate`
  void advance(double new_rate, double elapsed)
  {
    const double new_d1 = (new_rate - rate) / elapsed;
    d2                  = span > 0.0 ? (new_d1 - d1) / (elapsed + span) : 0.0;
    d1                  = new_d1;
    span                = elapsed;
    rate                = new_rate;
  }
};

/* the starting h of a solve `elapsed` + dt after the particle's last solve, moved
   from its h at `elapsed` (the start of this step: h of that solve itself where
   elapsed is 0, else the h predicted for the step before) along the history; the
   first step after a solve starts from the root that solve's Newton step points to
   (log_h_newton = -(N - NNGB)/(h dN/dh) at its accepted h, inside the tolerance:
   the error left in the accepted h is not carried on). The change in ln h is
   bounded by +-bound */
inline double predicted_h(double h, const RateHistory &history, double log_h_newton, double elapsed,
                          double dt, double bound)
{
  double change = history.log_h_change(elapsed + dt) - history.log_h_change(elapsed);
  if (elapsed == 0.0) change += log_h_newton;
  return h * std::exp(std::max(-bound, std::min(bound, change)));
}

// the Newton step ln h* - ln h past the accepted h of a converged solve whose
// residual |N - NNGB| is at least min_residual (0 otherwise: a residual far inside
// the tolerance is not worth carrying, and an h that nothing moves stays as it is)
inline double log_h_newton_step(const SmoothingSolution &s, double min_residual)
{
  if (s.status != SmoothingStatus::CONVERGED || !(s.sums.dmeasure > 0.0) ||
      !(std::fabs(s.residual) >= min_residual))
    return 0.0;
  return -s.residual / (s.h * s.sums.dmeasure);
}

}    // namespace SPHDI

#endif
