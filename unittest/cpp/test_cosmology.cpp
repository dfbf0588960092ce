// Unit tests of the expanding background (src/SPH-DI/sphdi_cosmology.h): cosmic
// time, its inverse and the drift and kick integrals against the closed forms of
// Einstein-de Sitter, flat Lambda-CDM, an open matter-only and a radiation-only
// universe, to 1e-12 relative; and the refusal of universes that do not expand.
#include "sphdi_cosmology.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

using SPHDI::Cosmology;

namespace {

constexpr double REL         = 1.0e-12;
const double SCALE_FACTORS[] = {1.0e-4, 1.0e-2, 0.1, 0.5, 1.0, 3.0};

void expect_rel(double got, double want, double rel, const char *what, double a)
{
  EXPECT_NEAR(got, want, rel * std::fabs(want)) << what << " at a = " << a;
}

TEST(Cosmology, EinsteinDeSitterTime)
{
  const double H0 = 0.1;
  const Cosmology eds(H0, 1.0, 0.0, 0.0, 3.0);
  EXPECT_EQ(eds.omega_k(), 0.0);
  for (double a : SCALE_FACTORS) {
    expect_rel(eds.time(a), 2.0 / (3.0 * H0) * std::pow(a, 1.5), REL, "t(a)", a);
    expect_rel(eds.hubble(a), H0 * std::pow(a, -1.5), REL, "H(a)", a);
  }
}

TEST(Cosmology, EinsteinDeSitterKickIntegrals)
{
  // int a^-p dt = int a^(1/2 - p) da / H0 = [a^(3/2 - p) / (3/2 - p)] / H0
  const double H0 = 2.5;
  const Cosmology eds(H0, 1.0, 0.0);
  const double a1 = 0.01, a2 = 1.0;
  for (double p : {0.0, 1.0, 2.0, 3.0 * (5.0 / 3.0 - 1.0), 3.0 * (1.4 - 1.0)}) {
    const double q     = 1.5 - p;
    const double exact = (std::pow(a2, q) - std::pow(a1, q)) / (q * H0);
    expect_rel(eds.kick_integral(a1, a2, p), exact, REL, "kick integral", p);
    expect_rel(eds.kick_integral(a2, a1, p), -exact, REL, "reversed kick integral", p);
  }
  // the named factors are the integrals of dt/a^2, dt/a, dt/a^(3(gamma-1))
  EXPECT_DOUBLE_EQ(eds.drift_factor(a1, a2), eds.kick_integral(a1, a2, 2.0));
  EXPECT_DOUBLE_EQ(eds.gravity_kick_factor(a1, a2), eds.kick_integral(a1, a2, 1.0));
  EXPECT_DOUBLE_EQ(eds.hydro_kick_factor(a1, a2, 5.0 / 3.0), eds.kick_integral(a1, a2, 2.0));
  // a small step, as the integrator takes them
  const double b1 = 0.2, b2 = 0.2 * std::exp(0.01);
  expect_rel(eds.drift_factor(b1, b2), 2.0 * (std::pow(b1, -0.5) - std::pow(b2, -0.5)) / H0, REL,
             "drift factor over a small step", b1);
}

TEST(Cosmology, FlatLambdaCDMTime)
{
  const double H0 = 0.1, om = 0.3, ol = 0.7;
  const Cosmology lcdm(H0, om, ol);
  EXPECT_NEAR(lcdm.omega_k(), 0.0, 1e-16);
  for (double a : SCALE_FACTORS) {
    const double exact =
        2.0 / (3.0 * H0 * std::sqrt(ol)) * std::asinh(std::sqrt(ol / om) * std::pow(a, 1.5));
    expect_rel(lcdm.time(a), exact, REL, "t(a)", a);
    // the time as the 0-th kick integral from a small a on
    if (a > 1e-4)
      expect_rel(lcdm.kick_integral(1e-4, a, 0.0), exact - lcdm.time(1e-4), REL, "int dt", a);
  }
}

TEST(Cosmology, OpenMatterOnlyTime)
{
  // Omega_k = 1 - Omega_m: t = [sqrt(a (Om + Ok a))/Ok - Om/Ok^1.5 asinh(sqrt(Ok a/Om))] / H0
  const double H0 = 1.0, om = 0.3, ok = 0.7;
  const Cosmology open(H0, om, 0.0);
  EXPECT_NEAR(open.omega_k(), ok, 1e-16);
  for (double a : SCALE_FACTORS) {
    // the two terms cancel to O(a^1.5) at small a: evaluated in long double
    const long double al = a, oml = om, okl = ok;
    const long double exact = (std::sqrt(al * (oml + okl * al)) / okl -
                               oml / std::pow(okl, 1.5L) * std::asinh(std::sqrt(okl * al / oml))) /
                              H0;
    expect_rel(open.time(a), static_cast<double>(exact), REL, "t(a)", a);
  }
}

TEST(Cosmology, RadiationOnlyTime)
{
  // H = H0 a^-2: t = a^2 / (2 H0)
  const double H0 = 3.0;
  const Cosmology rad(H0, 0.0, 0.0, 1.0, 3.0);
  for (double a : SCALE_FACTORS) expect_rel(rad.time(a), a * a / (2.0 * H0), REL, "t(a)", a);
}

TEST(Cosmology, ScaleFactorInvertsTime)
{
  const Cosmology models[] = {
      Cosmology(0.1, 1.0, 0.0, 0.0, 3.0), Cosmology(0.1, 0.3, 0.7, 0.0, 3.0),
      Cosmology(0.1, 0.3, 0.7, 8.4e-5, 3.0), Cosmology(1.0, 0.3, 0.0, 0.0, 3.0)};
  for (const Cosmology &c : models)
    for (double a : SCALE_FACTORS) expect_rel(c.scale_factor(c.time(a)), a, REL, "a(t(a))", a);
}

// the physical flow a time-dependent viscosity switch sees in a comoving run
TEST(ComovingFactors, PhysicalFlow)
{
  const SPHDI::ComovingFactors none;    // outside a comoving run: the identity, to the bit
  EXPECT_EQ(none.physical_divergence(-0.37, 3), -0.37);
  EXPECT_EQ(none.physical_curl(0.21), 0.21);
  EXPECT_EQ(none.physical_length(0.05), 0.05);
  EXPECT_EQ(none.physical_sound_speed(1.3), 1.3);

  const double a = 0.25, H = 7.0, gamma = 5.0 / 3.0;
  SPHDI::ComovingFactors cf;
  cf.active       = true;
  cf.length_scale = a;
  cf.hubble_flow  = H * a;
  cf.sound_scale  = std::pow(a, -1.5 * (gamma - 1.0));
  // the Hubble flow alone (no peculiar velocity) expands at 3H; peculiar velocities
  // v = -H a x (comoving div_c = -3 H a) cancel it: gas at rest in physical space
  EXPECT_DOUBLE_EQ(cf.physical_divergence(0.0, 3), 3.0 * H);
  EXPECT_NEAR(cf.physical_divergence(-3.0 * H * a, 3), 0.0, 1e-14 * H);
  // a peculiar compression div_c per comoving length is div_c / a per physical length
  EXPECT_DOUBLE_EQ(cf.physical_divergence(-2.0, 3), -2.0 / a + 3.0 * H);
  EXPECT_DOUBLE_EQ(cf.physical_curl(2.0), 2.0 / a);
  EXPECT_DOUBLE_EQ(cf.physical_length(0.1), 0.1 * a);
  // u = a^(-3(gamma-1)) u_c: c = sqrt(gamma (gamma-1) u) is a^(-3(gamma-1)/2) c_c
  const double u_c = 2.0, c_c = std::sqrt(gamma * (gamma - 1.0) * u_c);
  const double c = std::sqrt(gamma * (gamma - 1.0) * u_c * std::pow(a, -3.0 * (gamma - 1.0)));
  EXPECT_NEAR(cf.physical_sound_speed(c_c), c, 1e-14 * c);
}

TEST(Cosmology, RefusesUniversesThatDoNotExpand)
{
  EXPECT_THROW(Cosmology(0.0, 1.0, 0.0), std::invalid_argument);
  EXPECT_THROW(Cosmology(-1.0, 1.0, 0.0), std::invalid_argument);
  EXPECT_THROW(Cosmology(1.0, -0.1, 1.1), std::invalid_argument);
  EXPECT_THROW(Cosmology(1.0, 0.0, 1.0), std::invalid_argument);    // de Sitter: no big bang
  EXPECT_THROW(Cosmology(1.0, 0.3, 0.7, -1e-5), std::invalid_argument);
  // closed, Omega_m = 3: a^4 E^2 = 3 a - 2 a^2 vanishes at a = 1.5 (turnaround)
  EXPECT_NO_THROW(Cosmology(1.0, 3.0, 0.0, 0.0, 1.4));
  EXPECT_THROW(Cosmology(1.0, 3.0, 0.0, 0.0, 2.0), std::invalid_argument);
  try {
    Cosmology(1.0, 3.0, 0.0, 0.0, 2.0);
  } catch (std::invalid_argument &e) {
    EXPECT_NE(std::string(e.what()).find("omega_m = 3"), std::string::npos) << e.what();
  }
}

}    // namespace
