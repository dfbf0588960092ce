/* SPH-DI: the expanding background. See sphdi_cosmology.h. */
#include "sphdi_cosmology.h"

#include <array>
#include <cmath>
#include <string>

namespace SPHDI {

namespace {

  constexpr int NGAUSS     = 16;
  constexpr double REL_TOL = 1.0e-15;
  constexpr int MAX_DEPTH  = 40;

  // nodes and weights of the NGAUSS-point Gauss-Legendre rule on [-1, 1] (Newton on
  // the Legendre polynomial from the Chebyshev guess: exact to round-off)
  struct GaussLegendre {
    std::array<double, NGAUSS> x, w;
    GaussLegendre()
    {
      const double pi = std::acos(-1.0);
      for (int i = 0; i < NGAUSS; i++) {
        double z  = std::cos(pi * (i + 0.75) / (NGAUSS + 0.5));
        double dp = 0.0;
        for (int it = 0; it < 100; it++) {
          double p0 = 1.0, p1 = z;
          for (int n = 2; n <= NGAUSS; n++) {
            const double p2 = ((2.0 * n - 1.0) * z * p1 - (n - 1.0) * p0) / n;
            p0              = p1;
            p1              = p2;
          }
          dp              = NGAUSS * (z * p1 - p0) / (z * z - 1.0);
          const double dz = p1 / dp;
          z -= dz;
          if (std::fabs(dz) < 1.0e-17) break;
        }
        x[i] = z;
        w[i] = 2.0 / ((1.0 - z * z) * dp * dp);
      }
    }
  };

  const GaussLegendre &gauss()
  {
    static const GaussLegendre rule;
    return rule;
  }

  template <typename F> double gauss_rule(const F &f, double lo, double hi)
  {
    const GaussLegendre &g = gauss();
    const double mid = 0.5 * (lo + hi), half = 0.5 * (hi - lo);
    double sum = 0.0;
    for (int i = 0; i < NGAUSS; i++) sum += g.w[i] * f(mid + half * g.x[i]);
    return half * sum;
  }

  // adaptive: halve an interval until its two halves agree with the whole to REL_TOL
  // of the total's magnitude
  template <typename F>
  double adaptive(const F &f, double lo, double hi, double whole, double scale, int depth)
  {
    const double mid  = 0.5 * (lo + hi);
    const double left = gauss_rule(f, lo, mid), right = gauss_rule(f, mid, hi);
    if (depth >= MAX_DEPTH || std::fabs(left + right - whole) <= REL_TOL * scale)
      return left + right;
    return adaptive(f, lo, mid, left, scale, depth + 1) +
           adaptive(f, mid, hi, right, scale, depth + 1);
  }

  template <typename F> double integrate(const F &f, double lo, double hi)
  {
    const double whole = gauss_rule(f, lo, hi);
    return adaptive(f, lo, hi, whole, std::fabs(whole), 0);
  }

  std::string str(double v)
  {
    char buf[64];
    std::snprintf(buf, sizeof(buf), "%.17g", v);
    return buf;
  }

}    // namespace

Cosmology::Cosmology(double H0, double omega_m, double omega_lambda, double omega_r, double amax) :
    H0_(H0), om_(omega_m), ol_(omega_lambda), or_(omega_r),
    ok_(1.0 - omega_m - omega_lambda - omega_r)
{
  if (!(H0 > 0.0) || !std::isfinite(H0))
    throw std::invalid_argument("H0 = " + str(H0) + " (must be > 0)");
  if (!(omega_m >= 0.0))
    throw std::invalid_argument("omega_m = " + str(omega_m) + " (must be >= 0)");
  if (!(omega_r >= 0.0))
    throw std::invalid_argument("omega_r = " + str(omega_r) + " (must be >= 0)");
  if (!std::isfinite(omega_lambda))
    throw std::invalid_argument("omega_lambda = " + str(omega_lambda) + " (must be finite)");
  if (!(omega_m + omega_r > 0.0))
    throw std::invalid_argument("omega_m + omega_r = " + str(omega_m + omega_r) +
                                " (must be > 0: a universe without matter or radiation has no "
                                "big bang to count the time from)");
  // a^4 E^2 = Or + Om a + Ok a^2 + OL a^4 must stay positive up to amax: otherwise
  // the universe stops expanding (recollapses) or never was at small a
  const int nsample = 4096;
  for (int k = 1; k <= nsample; k++) {
    const double a    = amax * k / nsample;
    const double e2a4 = or_ + a * (om_ + a * (ok_ + a * a * ol_));
    if (!(e2a4 > 0.0))
      throw std::invalid_argument("omega_m = " + str(omega_m) + ", omega_lambda = " +
                                  str(omega_lambda) + ": H(a)^2 <= 0 at a = " + str(a) +
                                  " (the universe does not expand up to a = " + str(amax) + ")");
  }
}

double Cosmology::E(double a) const
{
  const double ainv = 1.0 / a;
  return std::sqrt(ol_ + ainv * ainv * (ok_ + ainv * (om_ + ainv * or_)));
}

double Cosmology::time(double a) const
{
  if (!(a > 0.0)) return 0.0;
  // a = u^2: dt = 2 u^3 du / (H0 sqrt(Or + Om u^2 + Ok u^4 + OL u^8)), smooth at u = 0
  const auto integrand = [this](double u) {
    const double u2 = u * u;
    return 2.0 * u * u2 / std::sqrt(or_ + u2 * (om_ + u2 * (ok_ + u2 * u2 * ol_)));
  };
  return integrate(integrand, 0.0, std::sqrt(a)) / H0_;
}

double Cosmology::kick_integral(double a1, double a2, double p) const
{
  if (a1 == a2) return 0.0;
  // dt = d ln a / H
  const auto integrand = [this, p](double lna) {
    const double a = std::exp(lna);
    return std::exp(-p * lna) / E(a);
  };
  return integrate(integrand, std::log(a1), std::log(a2)) / H0_;
}

double Cosmology::scale_factor(double t) const
{
  if (!(t > 0.0)) return 0.0;
  // Newton in ln a (dt/d ln a = 1/H), from the matter- (or radiation-) dominated guess
  double lna = om_ > 0.0 ? (2.0 / 3.0) * std::log(1.5 * H0_ * std::sqrt(om_) * t)
                         : 0.5 * std::log(2.0 * H0_ * std::sqrt(or_) * t);
  for (int it = 0; it < 200; it++) {
    const double a = std::exp(lna);
    double step    = (t - time(a)) * hubble(a);
    step           = std::fmax(-1.0, std::fmin(1.0, step));
    lna += step;
    // Newton converges quadratically: after a step of 1e-9 the error is ~1e-18
    if (std::fabs(step) < 1.0e-9) break;
  }
  return std::exp(lna);
}

}    // namespace SPHDI
