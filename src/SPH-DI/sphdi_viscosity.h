/* SPH-DI artificial viscosity: Monaghan (1997) signal-velocity form with the
   Balsara (1995) switch (doc/theory.md, section 6).

   For an approaching pair (w_ij = v_ij . r_ij / |r_ij| < 0):
     v_sig = c_i + c_j - beta w_ij
     Pi_ij = -alpha_ij v_sig w_ij / (2 rhobar_ij),   rhobar_ij = (rho_i + rho_j)/2
   applied with the mean kernel gradient of the two smoothing lengths:
     m_i dv_i/dt   = -sum_j m_i m_j Pi_ij gradbar W_ij
     m_i du_i/dt   = 1/2 sum_j m_i m_j Pi_ij v_ij . gradbar W_ij
   which conserves momentum and total energy pair by pair. pi_ij is in speed^2 /
   density; pair disph turns it into energy units (sphdi_units.h).

   The coefficient alpha_ij is constant (switch none), alpha B_ij with the Balsara
   switch, or the mean (alpha_i + alpha_j)/2 of per-particle coefficients that
   evolve in time (Morris & Monaghan 1997; Cullen & Dehnen 2010). Their update
   rules are below; h is the package's smoothing length (kernel support 2h).
*/
#ifndef SPHDI_VISCOSITY_H
#define SPHDI_VISCOSITY_H

#include <cmath>

namespace SPHDI {

// Balsara switch B = |div v| / (|div v| + |curl v| + 1e-4 c / h)
inline double balsara_switch(double divv, double curlv, double c, double h)
{
  const double d     = std::fabs(divv);
  const double denom = d + curlv + 1.0e-4 * c / h;
  return denom > 0.0 ? d / denom : 0.0;
}

// signal velocity of a pair; w_ij <= 0 for approaching particles, else 0 enters
inline double signal_velocity(double ci, double cj, double beta, double w_ij)
{
  return ci + cj - beta * (w_ij < 0.0 ? w_ij : 0.0);
}

// how the per-particle alpha_i evolves (NONE: alpha_ij = alpha, no alpha_i)
enum class AlphaEvolution { NONE = 0, MM97 = 1, CD10 = 2 };

/* Morris & Monaghan (1997) with the source of Rosswog et al. (2000):
     d alpha/dt = -(alpha - alpha_min)/tau + S (alpha_max - alpha),
     tau = h/(C c),  S = max(-div v, 0).
   The equation is linear in alpha: with tau and S held at their values of the
   end of the step it is integrated exactly over dt,
     alpha_eq = (alpha_min/tau + S alpha_max)/(1/tau + S),
     alpha'   = alpha_eq + (alpha - alpha_eq) exp(-(1/tau + S) dt),
   stable for any dt (also tau < dt) and never leaving [alpha_min, alpha_max]. */
inline double mm97_alpha(double alpha, double divv, double c, double h, double dt, double alpha_min,
                         double alpha_max, double decay)
{
  const double decay_rate = decay * c / h;    // 1/tau
  const double source     = divv < 0.0 ? -divv : 0.0;
  const double rate       = decay_rate + source;
  if (!(rate > 0.0)) return alpha;
  const double eq = (alpha_min * decay_rate + source * alpha_max) / rate;
  return eq + (alpha - eq) * std::exp(-rate * dt);
}

/* the shear limiter of Cullen & Dehnen (2010) in its simple form (their R_i term
   and traceless shear tensor replaced by |curl v|, as the Balsara switch):
     xi = (div v)^2 / ((div v)^2 + |curl v|^2)   (0 where both vanish) */
inline double cd10_limiter(double divv, double curlv)
{
  const double d2    = divv * divv;
  const double denom = d2 + curlv * curlv;
  return denom > 0.0 ? d2 / denom : 0.0;
}

/* Cullen & Dehnen's (2010) local alpha. Their h is the support radius (2h here)
   and their signal velocity v = max_j [cbar_ij - min(0, w_ij)], which is half the
   package's v_sig,i = max(2 c_i, max_j [c_i + c_j - beta min(0, w_ij)]) for
   beta = 2; the package's is used, halved:
     A = xi max(-d(div v)/dt, 0) where div v < 0 (else 0),
     alpha_loc = alpha_max (2h)^2 A / ((v_sig/2)^2 + (2h)^2 A).
   The source acts only where the flow converges: a decelerating expansion (a
   rarefaction, d(div v)/dt < 0 at div v > 0) would otherwise switch it on. */
inline double cd10_local_alpha(double divv, double ddivv_dt, double xi, double h, double vsig,
                               double alpha_max)
{
  const double a       = divv < 0.0 && ddivv_dt < 0.0 ? -xi * ddivv_dt : 0.0;
  const double support = 2.0 * h;
  const double q       = support * support * a;
  const double v       = 0.5 * vsig;
  const double denom   = v * v + q;
  return denom > 0.0 ? alpha_max * q / denom : 0.0;
}

/* alpha jumps to alpha_loc where it is larger, else decays towards it (not below
   alpha_min) on tau = (2h)/(2 l (v_sig/2)) = 2h/(l v_sig), integrated exactly:
     alpha' = target + (alpha - target) exp(-dt/tau), target = max(alpha_loc, alpha_min) */
inline double cd10_alpha(double alpha, double alpha_loc, double h, double vsig, double dt,
                         double alpha_min, double decay)
{
  const double target = alpha_loc > alpha_min ? alpha_loc : alpha_min;
  if (alpha <= target) return target;
  const double decay_rate = decay * vsig / (2.0 * h);    // 1/tau
  return target + (alpha - target) * std::exp(-decay_rate * dt);
}

struct Viscosity {
  double alpha = 1.0;     // alpha of Pi_ij (0 switches the viscosity off)
  double beta  = 3.0;     // signal-velocity beta
  bool balsara = true;    // alpha_ij multiplied by (B_i + B_j)/2
  // time-dependent alpha_i in [alpha_min, alpha_max], decaying with the decay
  // constant (C of mm97, l of cd10)
  AlphaEvolution evolution = AlphaEvolution::NONE;
  double alpha_min = 0.0, alpha_max = 0.0, decay = 0.0;
  // the alpha_i of a new particle (< 0: alpha_max, the default)
  double alpha_start = -1.0;

  bool active() const { return alpha > 0.0; }
  // the Balsara factor enters alpha_ij (switch balsara, or mm97 balsara yes)
  bool uses_balsara() const { return active() && balsara; }
  bool time_dependent() const { return active() && evolution != AlphaEvolution::NONE; }

  // the literature defaults of a time-dependent switch
  void set_evolution(AlphaEvolution e)
  {
    evolution   = e;
    alpha_start = -1.0;
    if (e == AlphaEvolution::MM97) {    // Morris & Monaghan 1997; Rosswog et al. 2000
      alpha_min = 0.1;
      alpha_max = 1.0;
      decay     = 0.1;
    } else if (e == AlphaEvolution::CD10) {    // Cullen & Dehnen 2010
      alpha_min = 0.0;
      alpha_max = 2.0;
      decay     = 0.05;
    }
  }

  // the alpha_i a particle starts from: by default the largest, so that a start
  // from a discontinuity is viscous until the switch has seen the flow; a flow
  // without shocks at the start (a shear layer) may start lower
  double initial_alpha() const { return alpha_start >= 0.0 ? alpha_start : alpha_max; }

  // one step dt of alpha_i (time_dependent() only); ddivv_dt and vsig enter cd10
  double advance(double alpha_i, double divv, double curlv, double ddivv_dt, double c, double vsig,
                 double h, double dt) const
  {
    if (evolution == AlphaEvolution::MM97)
      return mm97_alpha(alpha_i, divv, c, h, dt, alpha_min, alpha_max, decay);
    const double loc =
        cd10_local_alpha(divv, ddivv_dt, cd10_limiter(divv, curlv), h, vsig, alpha_max);
    return cd10_alpha(alpha_i, loc, h, vsig, dt, alpha_min, decay);
  }

  // alpha_ij of a pair from the per-particle alpha_i and Balsara factors B_i (each
  // used only where the switch needs it)
  double pair_alpha(double alpha_i, double alpha_j, double b_i, double b_j) const
  {
    const double a = evolution != AlphaEvolution::NONE ? 0.5 * (alpha_i + alpha_j) : alpha;
    return balsara ? a * 0.5 * (b_i + b_j) : a;
  }

  // Pi_ij for a pair with w_ij = v_ij . r_ij / r (0 if receding)
  // zero (of either sign) for a receding pair, w_ij >= 0; without a branch, so
  // that the pair loop vectorises
  double pi_ij(double ci, double cj, double w_ij, double rho_i, double rho_j, double alpha_ij) const
  {
    const double approach = w_ij < 0.0 ? w_ij : 0.0;
    const double vsig     = signal_velocity(ci, cj, beta, w_ij);
    return -alpha_ij * vsig * approach / (rho_i + rho_j);
  }
};

}    // namespace SPHDI

#endif
