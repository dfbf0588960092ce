// Unit tests of the artificial conduction (src/SPH-DI/sphdi_conduction.h): the pair
// rates cancel (thermal energy conserved pair by pair), heat flows from hot to cold,
// Price's signal speed vanishes in pressure equilibrium, and the rate is the same
// physical rate in every LAMMPS unit style.
#include "lammps_unit_styles.h"
#include "sphdi_conduction.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

using SPHDI::Conduction;
using SPHDI::ConductionSignal;
using SPHDI::Units;

namespace {

Conduction make(double alpha, ConductionSignal signal)
{
  Conduction c;
  c.alpha  = alpha;
  c.signal = signal;
  return c;
}

TEST(Conduction, OffByDefault)
{
  EXPECT_FALSE(Conduction().active());
  EXPECT_TRUE(make(1.0, ConductionSignal::PRICE).active());
}

TEST(Conduction, PairRatesCancel)
{
  const Conduction c = make(0.7, ConductionSignal::PRICE);
  const double mi = 0.3, mj = 1.9, ui = 2.5, uj = 0.4, rhoi = 1.1, rhoj = 7.3;
  const double vsig    = c.signal_speed(2.0, 1.2, rhoi, rhoj, -0.3, Units{});
  const double vsig_ji = c.signal_speed(1.2, 2.0, rhoj, rhoi, -0.3, Units{});
  EXPECT_EQ(vsig, vsig_ji);
  const double rij = c.pair_rate(mi, mj, ui, uj, rhoi, rhoj, vsig, 4.2);
  const double rji = c.pair_rate(mj, mi, uj, ui, rhoj, rhoi, vsig, 4.2);
  EXPECT_NEAR(rij + rji, 0.0, 1e-15 * std::fabs(rij));
  // hot i loses, cold j gains
  EXPECT_LT(rij, 0.0);
  EXPECT_GT(rji, 0.0);
  // equal energies: nothing flows
  EXPECT_EQ(c.pair_rate(mi, mj, ui, ui, rhoi, rhoj, vsig, 4.2), 0.0);
}

TEST(Conduction, TheFormula)
{
  // -alpha m_i m_j v (u_i - u_j) |gradbar W| / rhobar, rhobar = (rho_i + rho_j)/2
  const Conduction c = make(1.0, ConductionSignal::PRICE);
  const double rate  = c.pair_rate(2.0, 3.0, 5.0, 1.0, 1.0, 3.0, 0.5, 0.25);
  EXPECT_DOUBLE_EQ(rate, -1.0 * 2.0 * 3.0 * 0.5 * 4.0 * 0.25 / 2.0);
  EXPECT_DOUBLE_EQ(
      make(2.0, ConductionSignal::PRICE).pair_rate(2.0, 3.0, 5.0, 1.0, 1.0, 3.0, 0.5, 0.25),
      2.0 * rate);
}

TEST(Conduction, PriceSignalVanishesInPressureEquilibrium)
{
  const Conduction c = make(1.0, ConductionSignal::PRICE);
  // a contact: rho and u jump, P the same: no conduction whatever the flow
  EXPECT_EQ(c.signal_speed(2.5, 2.5, 4.0, 1.0, -3.0, Units{}), 0.0);
  // sqrt(|dP| / rhobar)
  EXPECT_DOUBLE_EQ(c.signal_speed(3.0, 1.0, 1.0, 3.0, 0.0, Units{}), 1.0);
  EXPECT_DOUBLE_EQ(c.signal_speed(1.0, 3.0, 1.0, 3.0, 5.0, Units{}), 1.0);
}

TEST(Conduction, VelocitySignalIsTheApproachSpeed)
{
  const Conduction c = make(1.0, ConductionSignal::VELOCITY);
  EXPECT_EQ(c.signal_speed(2.0, 1.0, 1.0, 1.0, -0.75, Units{}), 0.75);
  EXPECT_EQ(c.signal_speed(2.0, 1.0, 1.0, 1.0, 0.75, Units{}), 0.75);
  // at rest: no conduction even across a pressure jump
  EXPECT_EQ(c.signal_speed(2.0, 1.0, 1.0, 1.0, 0.0, Units{}), 0.0);
}

const std::vector<UnitStyle> &STYLES = LAMMPS_UNIT_STYLES;

// a pair given in lj units, expressed in a style whose distance, mass and time
// units are L, M, T lj units (energy unit E = M L^2 / (mvv2e T^2)): the energy rate
// must be the same physical rate, and the desph fix sph integrates
// (mvv2e x rate, advanced with ftm2v) must change esph by it
TEST(Conduction, SameRateInEveryUnitStyle)
{
  const double L = 0.37, M = 5.1, T = 0.013;
  const int D     = 3;
  const double mi = 0.2, mj = 0.5, ui = 3.0, uj = 1.0, pi = 2.0, pj = 0.5, rhoi = 1.0, rhoj = 2.0;
  const double w = -0.8, gradW = 3.3;    // speed, 1/distance^(D+1)
  for (auto signal : {ConductionSignal::PRICE, ConductionSignal::VELOCITY}) {
    const Conduction c   = make(1.0, signal);
    const double v_lj    = c.signal_speed(pi, pj, rhoi, rhoj, w, Units{});
    const double rate_lj = c.pair_rate(mi, mj, ui, uj, rhoi, rhoj, v_lj, gradW);
    for (const auto &s : STYLES) {
      const Units units{s.mvv2e, s.ftm2v};
      const double E  = M * L * L / (s.mvv2e * T * T);
      const double Ld = std::pow(L, D);
      const double v =
          c.signal_speed(pi * Ld / E, pj * Ld / E, rhoi * Ld / M, rhoj * Ld / M, w * T / L, units);
      EXPECT_NEAR(v, v_lj * T / L, 1e-14 * v_lj * T / L) << s.name;
      const double rate     = c.pair_rate(mi / M, mj / M, ui * M / E, uj * M / E, rhoi * Ld / M,
                                          rhoj * Ld / M, v, gradW * Ld * L);
      const double expected = rate_lj * T / E;    // energy per time, in the style
      EXPECT_NEAR(rate, expected, 1e-14 * std::fabs(expected)) << s.name;
      EXPECT_NEAR(units.esph_rate(units.esph_rate_for_fix_sph(rate)), expected,
                  1e-6 * std::fabs(expected))
          << s.name;
    }
  }
}

/* a comoving run: with u_c = a^eps u, rho_c = a^3 rho, P_c = a^(3 gamma) P and the
   comoving gradient a^4 |grad W|, price's speed times comoving_signal_scale is the
   physical one and pair_rate of the comoving quantities is a^(1+eps) times the
   physical rate (its 1/a is the kick int dt/a of fix disph/cosmo, a^eps makes u_c) */
TEST(Conduction, ComovingRateIsThePhysicalOne)
{
  const Units units{1.0, 1.0};
  const double a = 0.3, gamma = 5.0 / 3.0, eps = 3.0 * (gamma - 1.0);
  SPHDI::ComovingFactors cf;
  cf.active       = true;
  cf.length_scale = a;
  cf.sound_scale  = std::pow(a, -0.5 * eps);
  const double mi = 0.7, mj = 1.1, ui = 3.0, uj = 1.5, rhoi = 2.0, rhoj = 1.2, grad = 4.0;
  const double pi = (gamma - 1.0) * rhoi * ui, pj = (gamma - 1.0) * rhoj * uj;
  const double a3 = a * a * a, aeps = std::pow(a, eps);
  for (ConductionSignal signal : {ConductionSignal::PRICE, ConductionSignal::VELOCITY}) {
    const Conduction c = make(0.8, signal);
    const double w     = -0.4;    // the physical approach speed
    const double v     = c.signal_speed(pi, pj, rhoi, rhoj, w, units);
    const double vc    = c.comoving_signal_scale(cf) * c.signal_speed(std::pow(a, 3.0 * gamma) * pi,
                                                                      std::pow(a, 3.0 * gamma) * pj,
                                                                      a3 * rhoi, a3 * rhoj, w, units);
    EXPECT_NEAR(vc, v, 1e-14 * v);
    const double physical = c.pair_rate(mi, mj, ui, uj, rhoi, rhoj, v, grad);
    const double comoving =
        c.pair_rate(mi, mj, aeps * ui, aeps * uj, a3 * rhoi, a3 * rhoj, vc, a3 * a * grad);
    EXPECT_NEAR(comoving, a * aeps * physical, 1e-14 * std::fabs(a * aeps * physical));
  }
}

TEST(Conduction, ParseAndName)
{
  EXPECT_EQ(Conduction::parse("price"), ConductionSignal::PRICE);
  EXPECT_EQ(Conduction::parse("velocity"), ConductionSignal::VELOCITY);
  EXPECT_STREQ(Conduction::name(ConductionSignal::PRICE), "price");
  EXPECT_STREQ(Conduction::name(ConductionSignal::VELOCITY), "velocity");
  EXPECT_THROW(Conduction::parse("wadsley"), std::invalid_argument);
}

}    // namespace
