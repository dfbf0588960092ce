// Unit tests of the gravitational softening and the Ewald split
// (src/SPH-DI/sphdi_softening.h): the spline-softened potential is the potential
// of a mass spread with the SPH-DI cubic kernel W(r, h/2), the force is minus its
// gradient, both are Newtonian beyond h, and the Ewald long-range part is smooth
// and adds up with the short-range part to 1/r.
#include "sphdi_kernel.h"
#include "sphdi_softening.h"

#include <gtest/gtest.h>

#include <cmath>

using SPHDI::EwaldSplit;
using SPHDI::Kernel;
using SPHDI::KernelType;
using SPHDI::SplineSoftening;

namespace {

constexpr double PI = SPHDI::SOFTENING_PI;

// composite Simpson of f on [a, b] with n (even) intervals
template <class F> double simpson(F f, double a, double b, int n)
{
  const double dx = (b - a) / n;
  double sum      = f(a) + f(b);
  for (int i = 1; i < n; i++) sum += (i % 2 ? 4.0 : 2.0) * f(a + i * dx);
  return sum * dx / 3.0;
}

TEST(Softening, NewtonianBeyondSofteningLength)
{
  const double h = 0.7;
  for (double r : {0.7, 0.70000001, 0.9, 1.5, 10.0, 1e3}) {
    EXPECT_DOUBLE_EQ(SplineSoftening::S(r, h), 1.0 / r) << r;
    EXPECT_DOUBLE_EQ(SplineSoftening::K(r, h), 1.0 / (r * r * r)) << r;
    EXPECT_DOUBLE_EQ(SplineSoftening::enclosed_fraction(r, h), 1.0) << r;
  }
}

TEST(Softening, ZeroSofteningIsPlainNewton)
{
  for (double r : {1e-3, 0.3, 2.0}) {
    EXPECT_DOUBLE_EQ(SplineSoftening::S(r, 0.0), 1.0 / r);
    EXPECT_DOUBLE_EQ(SplineSoftening::K(r, 0.0), 1.0 / (r * r * r));
  }
}

TEST(Softening, ContinuousAtBreakPoints)
{
  const double h = 1.3;
  for (double u : {0.5, 1.0}) {
    const double r = u * h;
    const double e = 1e-12;
    EXPECT_NEAR(SplineSoftening::S(r - e, h), SplineSoftening::S(r + e, h), 1e-10);
    EXPECT_NEAR(SplineSoftening::K(r - e, h), SplineSoftening::K(r + e, h), 1e-9);
  }
}

TEST(Softening, CentralValuesAndPlummerEquivalent)
{
  for (double h : {0.05, 1.0, 3.0}) {
    EXPECT_NEAR(SplineSoftening::S(0.0, h) * h, SplineSoftening::central_potential, 1e-14);
    EXPECT_NEAR(SplineSoftening::K(0.0, h) * h * h * h, 32.0 / 3.0, 1e-13);
  }
}

TEST(Softening, ForceIsMinusGradientOfPotential)
{
  const double h = 0.9;
  for (double r = 0.013; r < 1.3 * h; r += 0.0377) {
    const double e    = 1e-6 * h;
    const double dSdr = (SplineSoftening::S(r + e, h) - SplineSoftening::S(r - e, h)) / (2 * e);
    EXPECT_NEAR(SplineSoftening::K(r, h), -dSdr / r, 1e-7 * SplineSoftening::K(r, h)) << r;
  }
}

// the spread mass has density m W(r, h/2) with the SPH-DI cubic kernel
TEST(Softening, DensityIsTheCubicKernel)
{
  const Kernel cubic(KernelType::CUBIC, 3, false);
  const double h = 0.8;
  for (double r = 0.02; r < h; r += 0.0531) {
    const double e  = 1e-6;
    const double dM = (SplineSoftening::enclosed_fraction(r + e, h) -
                       SplineSoftening::enclosed_fraction(r - e, h)) /
                      (2 * e);
    EXPECT_NEAR(dM, 4.0 * PI * r * r * cubic.W(r, 0.5 * h), 1e-6) << r;
  }
  EXPECT_NEAR(SplineSoftening::enclosed_fraction(h * (1 - 1e-12), h), 1.0, 1e-10);
}

// S(r) = M(r)/r + 4 pi int_r^h W(s, h/2) s ds: the potential of the spread mass
TEST(Softening, PotentialOfTheSpreadMass)
{
  const Kernel cubic(KernelType::CUBIC, 3, false);
  const double h = 1.7;
  for (double r : {0.0, 0.1, 0.5, 0.85, 1.2, 1.69}) {
    const double outer = simpson(
        [&](double s) {
          return 4.0 * PI * s * cubic.W(s, 0.5 * h);
        },
        r, h, 4000);
    const double inner = r > 0 ? SplineSoftening::enclosed_fraction(r, h) / r : 0.0;
    EXPECT_NEAR(SplineSoftening::S(r, h), inner + outer, 1e-10) << r;
  }
}

TEST(EwaldSplit, PartsAddUpToNewton)
{
  for (double g : {0.3, 1.0, 4.5}) {
    for (double r : {1e-4, 0.02, 0.1, 0.7, 2.0, 5.0}) {
      const double S = EwaldSplit::S_long(r, g) + EwaldSplit::S_short(r, g);
      const double K = EwaldSplit::K_long(r, g) + EwaldSplit::K_short(r, g);
      EXPECT_NEAR(S * r, 1.0, 1e-13) << g << " " << r;
      EXPECT_NEAR(K * r * r * r, 1.0, 1e-10) << g << " " << r;
    }
  }
}

TEST(EwaldSplit, LongRangeForceIsMinusGradient)
{
  const double g = 2.3;
  for (double r = 0.004; r < 3.0; r += 0.0613) {
    const double e = 1e-6;
    const double d = (EwaldSplit::S_long(r + e, g) - EwaldSplit::S_long(r - e, g)) / (2 * e);
    EXPECT_NEAR(EwaldSplit::K_long(r, g), -d / r, 1e-7 * std::fabs(EwaldSplit::K_long(0, g))) << r;
  }
}

TEST(EwaldSplit, SeriesMatchesClosedFormAtSwitch)
{
  const double g     = 1.0;
  const double x     = 0.1;
  const double below = EwaldSplit::K_long(x * (1 - 1e-12), g);
  const double above = EwaldSplit::K_long(x * (1 + 1e-12), g);
  EXPECT_NEAR(below, above, 1e-12 * above);
  // limit r -> 0: g^3 4/(3 sqrt(pi)) and 2g/sqrt(pi)
  EXPECT_NEAR(EwaldSplit::K_long(0.0, 3.0), 27.0 * 4.0 / (3.0 * std::sqrt(PI)), 1e-12);
  EXPECT_NEAR(EwaldSplit::S_long(0.0, 3.0), 6.0 / std::sqrt(PI), 1e-14);
}

}    // namespace
