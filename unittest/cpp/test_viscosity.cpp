// Unit tests of the artificial viscosity and its switches (src/SPH-DI/sphdi_viscosity.h):
// the exact (exponential) step of the Morris & Monaghan equation against a fine
// explicit integration of the same ODE, its bounds and stability for dt >> tau,
// the Cullen & Dehnen local alpha, jump and decay, and the pair coefficient.
#include "sphdi_viscosity.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

using SPHDI::AlphaEvolution;
using SPHDI::Viscosity;

namespace {

// d alpha/dt = -(alpha - amin) c C / h + max(-divv, 0) (amax - alpha), RK4 with n steps
double mm97_rk4(double alpha, double divv, double c, double h, double dt, double amin, double amax,
                double decay, int n)
{
  auto rate = [&](double a) {
    return -(a - amin) * decay * c / h + std::max(-divv, 0.0) * (amax - a);
  };
  const double k = dt / n;
  for (int i = 0; i < n; i++) {
    const double k1 = rate(alpha), k2 = rate(alpha + 0.5 * k * k1);
    const double k3 = rate(alpha + 0.5 * k * k2), k4 = rate(alpha + k * k3);
    alpha += k / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
  }
  return alpha;
}

}    // namespace

TEST(MM97, ExactStepMatchesTheOdeWithFrozenCoefficients)
{
  for (double divv : {-3.0, -0.2, 0.0, 1.5}) {
    for (double alpha0 : {0.1, 0.5, 1.0}) {
      const double step = SPHDI::mm97_alpha(alpha0, divv, 2.0, 0.05, 0.03, 0.1, 1.0, 0.1);
      const double ref  = mm97_rk4(alpha0, divv, 2.0, 0.05, 0.03, 0.1, 1.0, 0.1, 2000);
      EXPECT_NEAR(step, ref, 1e-12) << divv << " " << alpha0;
    }
  }
}

TEST(MM97, DecaysToAlphaMinOnTau)
{
  // no compression: alpha - amin falls by e^-1 per tau = h/(C c)
  const double h = 0.1, c = 1.0, C = 0.1, tau = h / (C * c);
  const double a = SPHDI::mm97_alpha(1.0, 0.5, c, h, tau, 0.1, 1.0, C);
  EXPECT_NEAR(a - 0.1, 0.9 * std::exp(-1.0), 1e-14);
}

TEST(MM97, StableAndBoundedForStepsLongerThanTau)
{
  // tau = 1e-3 and dt = 10: the explicit Euler step would overshoot to ~ -9e3
  for (double divv : {-1e4, -1.0, 0.0}) {
    const double a = SPHDI::mm97_alpha(1.0, divv, 1.0, 1e-4, 10.0, 0.1, 1.0, 0.1);
    EXPECT_GE(a, 0.1);
    EXPECT_LE(a, 1.0);
    // the equilibrium of the frozen ODE
    const double s = std::max(-divv, 0.0), r = 1.0 / 1e-3;
    EXPECT_NEAR(a, (0.1 * r + s * 1.0) / (r + s), 1e-12);
  }
  // a strong compression drives alpha to alpha_max
  EXPECT_NEAR(SPHDI::mm97_alpha(0.1, -1e8, 1.0, 1.0, 1.0, 0.1, 1.5, 0.1), 1.5, 1e-6);
}

TEST(CD10, Limiter)
{
  EXPECT_DOUBLE_EQ(SPHDI::cd10_limiter(0.0, 0.0), 0.0);
  EXPECT_DOUBLE_EQ(SPHDI::cd10_limiter(-2.0, 0.0), 1.0);
  EXPECT_DOUBLE_EQ(SPHDI::cd10_limiter(1.0, 1.0), 0.5);
  EXPECT_NEAR(SPHDI::cd10_limiter(1e-3, 1.0), 1e-6, 1e-12);    // shear: no viscosity
}

TEST(CD10, LocalAlpha)
{
  // no source where div v grows (expansion starts, compression ends), nor in an
  // expansion that slows down
  EXPECT_DOUBLE_EQ(SPHDI::cd10_local_alpha(-1.0, +5.0, 1.0, 0.1, 2.0, 2.0), 0.0);
  EXPECT_DOUBLE_EQ(SPHDI::cd10_local_alpha(+1.0, -5.0, 1.0, 0.1, 2.0, 2.0), 0.0);
  // (2h)^2 A = (v_sig/2)^2: half of alpha_max
  const double h = 0.1, vsig = 2.0, amax = 2.0;
  const double A = (0.5 * vsig) * (0.5 * vsig) / (4 * h * h);
  EXPECT_NEAR(SPHDI::cd10_local_alpha(-1.0, -A, 1.0, h, vsig, amax), 1.0, 1e-14);
  EXPECT_NEAR(SPHDI::cd10_local_alpha(-1.0, -A, 0.5, h, vsig, amax), amax * 0.5 / 1.5, 1e-14);
  // a strong source: alpha_max
  EXPECT_NEAR(SPHDI::cd10_local_alpha(-1.0, -1e12, 1.0, h, vsig, amax), amax, 1e-9);
}

TEST(CD10, JumpsUpAndDecaysOnTau)
{
  const double h = 0.1, vsig = 2.0, l = 0.05, tau = 2 * h / (l * vsig);
  // alpha below alpha_loc: takes it at once
  EXPECT_DOUBLE_EQ(SPHDI::cd10_alpha(0.1, 0.8, h, vsig, 1e-6, 0.0, l), 0.8);
  // above: decays towards alpha_loc with e^-1 per tau
  EXPECT_NEAR(SPHDI::cd10_alpha(1.0, 0.2, h, vsig, tau, 0.0, l), 0.2 + 0.8 * std::exp(-1.0), 1e-14);
  // never below alpha_min, stable for dt >> tau
  EXPECT_NEAR(SPHDI::cd10_alpha(1.0, 0.0, h, vsig, 1e6 * tau, 0.05, l), 0.05, 1e-14);
}

TEST(Viscosity, Defaults)
{
  Viscosity v;
  v.set_evolution(AlphaEvolution::MM97);
  EXPECT_TRUE(v.time_dependent());
  EXPECT_DOUBLE_EQ(v.alpha_min, 0.1);
  EXPECT_DOUBLE_EQ(v.alpha_max, 1.0);
  EXPECT_DOUBLE_EQ(v.decay, 0.1);
  EXPECT_DOUBLE_EQ(v.initial_alpha(), 1.0);
  v.set_evolution(AlphaEvolution::CD10);
  EXPECT_DOUBLE_EQ(v.alpha_min, 0.0);
  EXPECT_DOUBLE_EQ(v.alpha_max, 2.0);
  EXPECT_DOUBLE_EQ(v.decay, 0.05);
  v.alpha = 0.0;    // viscosity 0: off, whatever the switch
  EXPECT_FALSE(v.time_dependent());
}

TEST(Viscosity, PairAlpha)
{
  Viscosity v;
  v.alpha   = 0.7;
  v.balsara = false;
  EXPECT_DOUBLE_EQ(v.pair_alpha(5.0, 9.0, 0.1, 0.3), 0.7);    // constant
  v.balsara = true;
  EXPECT_DOUBLE_EQ(v.pair_alpha(5.0, 9.0, 0.1, 0.3), 0.7 * 0.2);
  v.set_evolution(AlphaEvolution::MM97);
  EXPECT_DOUBLE_EQ(v.pair_alpha(0.2, 0.6, 0.1, 0.3), 0.4 * 0.2);    // mm97 with balsara
  v.balsara = false;
  EXPECT_DOUBLE_EQ(v.pair_alpha(0.2, 0.6, 0.1, 0.3), 0.4);
}

TEST(Viscosity, AdvanceDispatches)
{
  Viscosity v;
  v.set_evolution(AlphaEvolution::MM97);
  EXPECT_DOUBLE_EQ(v.advance(0.5, -2.0, 0.3, 0.0, 1.5, 3.0, 0.1, 0.01),
                   SPHDI::mm97_alpha(0.5, -2.0, 1.5, 0.1, 0.01, 0.1, 1.0, 0.1));
  v.set_evolution(AlphaEvolution::CD10);
  const double loc =
      SPHDI::cd10_local_alpha(-2.0, -40.0, SPHDI::cd10_limiter(-2.0, 0.3), 0.1, 3.0, 2.0);
  EXPECT_DOUBLE_EQ(v.advance(0.5, -2.0, 0.3, -40.0, 1.5, 3.0, 0.1, 0.01),
                   SPHDI::cd10_alpha(0.5, loc, 0.1, 3.0, 0.01, 0.0, 0.05));
}
