/* SPH-DI gravitational softening and the Ewald / MSM splits of 1/r.

   Spline softening (Hernquist & Katz 1989; the form of GADGET-2, Springel 2005):
   the mass of a particle is spread with the cubic spline of compact support h
   (h = the softening length of pair grav/cut and grav/long), which is the SPH-DI
   cubic kernel W(r, h/2) of sphdi_kernel.h. The pair potential energy is
     E(r) = -G m_i m_j S(r, h),      S = softened 1/r,
   and the force on i is
     F_i = -G m_i m_j K(r, h) (x_i - x_j),   K = -(1/r) dS/dr = softened 1/r^3.
   With u = r/h:
     S = (1/h) [14/5 - 16/3 u^2 + 48/5 u^4 - 32/5 u^5]                 0 <= u < 1/2
     S = (1/h) [16/5 - 1/(15u) - 32/3 u^2 + 16 u^3 - 48/5 u^4 + 32/15 u^5]  1/2 <= u < 1
     S = 1/r                                                              u >= 1
     K = (1/h^3) [32/3 - 192/5 u^2 + 32 u^3]                              0 <= u < 1/2
     K = (1/h^3) [64/3 - 48 u + 192/5 u^2 - 32/3 u^3 - 1/(15 u^3)]       1/2 <= u < 1
     K = 1/r^3                                                            u >= 1
   so the force is exactly Newtonian for r >= h, S(0) = 2.8/h (Plummer-equivalent
   softening eps = h/2.8) and the force is finite and vanishes linearly at r = 0.
   h = 0 means no softening (plain 1/r).

   Long-range parts subtracted by pair grav/long (the kspace solver adds them back):
   - Ewald / PPPM with splitting parameter g:  L_S = erf(g r)/r,
       L_K = -(1/r) d/dr L_S = [erf(g r) - (2 g r/sqrt(pi)) exp(-g^2 r^2)] / r^3,
     evaluated with its Taylor series for small g r (the two terms cancel);
   - MSM with cutoff a and smoothing gamma(rho) of the kspace style (rho = r/a):
       L_S = gamma(rho)/a,  L_K = -gamma'(rho) / (a^2 r).
*/
#ifndef SPHDI_SOFTENING_H
#define SPHDI_SOFTENING_H

#include <cmath>

namespace SPHDI {

constexpr double SOFTENING_PI     = 3.14159265358979323846;
constexpr double TWO_OVER_SQRT_PI = 1.12837916709551257390;    // 2/sqrt(pi)

struct SplineSoftening {
  // S(0) h: the softened potential at zero separation is -G m_i m_j * 2.8/h
  static constexpr double central_potential = 2.8;

  // softened 1/r
  static double S(double r, double h)
  {
    if (!(r < h)) return 1.0 / r;
    const double hinv = 1.0 / h;
    const double u    = r * hinv;
    const double u2   = u * u;
    if (u < 0.5)
      return hinv * (14.0 / 5.0 + u2 * (-16.0 / 3.0 + u2 * (48.0 / 5.0 - 32.0 / 5.0 * u)));
    return hinv * (16.0 / 5.0 - 1.0 / (15.0 * u) +
                   u2 * (-32.0 / 3.0 + u * (16.0 + u * (-48.0 / 5.0 + 32.0 / 15.0 * u))));
  }

  // softened 1/r^3 = -(1/r) dS/dr
  static double K(double r, double h)
  {
    if (!(r < h)) return 1.0 / (r * r * r);
    const double hinv  = 1.0 / h;
    const double hinv3 = hinv * hinv * hinv;
    const double u     = r * hinv;
    const double u2    = u * u;
    if (u < 0.5) return hinv3 * (32.0 / 3.0 + u2 * (-192.0 / 5.0 + 32.0 * u));
    return hinv3 *
           (64.0 / 3.0 + u * (-48.0 + u * (192.0 / 5.0 - 32.0 / 3.0 * u)) - 1.0 / (15.0 * u2 * u));
  }

  // mass fraction of the spread particle inside radius r (M(r)/m); 1 for r >= h
  static double enclosed_fraction(double r, double h)
  {
    if (!(r < h)) return 1.0;
    return K(r, h) * r * r * r;
  }
};

// long-range (smooth) part of 1/r in the Ewald split with parameter g
struct EwaldSplit {
  // erf(g r)/r, with the r -> 0 limit 2g/sqrt(pi)
  static double S_long(double r, double g)
  {
    const double x = g * r;
    if (x < 1.0e-8) return TWO_OVER_SQRT_PI * g * (1.0 - x * x / 3.0);
    return std::erf(x) / r;
  }

  // -(1/r) d/dr [erf(g r)/r] = g^3 * Lk(g r)
  static double K_long(double r, double g)
  {
    const double x  = g * r;
    const double g3 = g * g * g;
    if (x < 0.1) {
      // Lk(x) = (2/sqrt(pi)) sum_{n>=1} (-1)^(n+1) 2n x^(2n-2) / (n! (2n+1))
      const double x2 = x * x;
      const double series =
          2.0 / 3.0 +
          x2 * (-2.0 / 5.0 +
                x2 * (1.0 / 7.0 + x2 * (-1.0 / 27.0 + x2 * (1.0 / 132.0 + x2 * (-1.0 / 780.0)))));
      return g3 * TWO_OVER_SQRT_PI * series;
    }
    const double x3 = x * x * x;
    return g3 * (std::erf(x) - TWO_OVER_SQRT_PI * x * std::exp(-x * x)) / x3;
  }

  // short-range parts erfc(g r)/r and -(1/r) d/dr [erfc(g r)/r] (r > 0)
  static double S_short(double r, double g) { return std::erfc(g * r) / r; }
  static double K_short(double r, double g)
  {
    const double x = g * r;
    return (std::erfc(x) + TWO_OVER_SQRT_PI * x * std::exp(-x * x)) / (r * r * r);
  }
};

}    // namespace SPHDI

#endif
