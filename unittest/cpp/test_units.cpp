// Unit tests of the unit conversions (src/SPH-DI/sphdi_units.h) with the constants
// of LAMMPS' unit styles (force->mvv2e, force->ftm2v of the 22 Jul 2025 wheel):
// the sound speed of a gas converts like a speed, the viscosity's Pi like a
// specific energy, and the thermal energy fix sph integrates changes exactly as
// the kinetic energy of the same forces does (total energy conserved).
#include "lammps_unit_styles.h"
#include "sphdi_units.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

using SPHDI::Units;

namespace {

const std::vector<UnitStyle> &STYLES = LAMMPS_UNIT_STYLES;

TEST(Units, EveryLammpsStyleIsConsistent)
{
  for (const auto &s : STYLES) EXPECT_TRUE((Units{s.mvv2e, s.ftm2v}.consistent())) << s.name;
  EXPECT_FALSE((Units{2.0, 1.0}.consistent()));
  EXPECT_FALSE((Units{0.0, 1.0}.consistent()));
}

// a gas of specific energy u (lj) expressed in a style whose distance, mass and
// time units are L, M, T lj units: energy unit E = M L^2 / (mvv2e T^2)
TEST(Units, SoundSpeedConvertsLikeASpeed)
{
  const double L = 0.37, M = 5.1, T = 0.013, gamma = 5.0 / 3.0, u_lj = 0.9;
  const double c_lj = Units{}.sound_speed(gamma, u_lj);
  for (const auto &s : STYLES) {
    const Units units{s.mvv2e, s.ftm2v};
    const double E = M * L * L / (s.mvv2e * T * T);
    const double u = u_lj * M / E;    // energy per mass in the style
    EXPECT_NEAR(units.sound_speed(gamma, u), c_lj * T / L, 1e-14 * c_lj * T / L) << s.name;
    // kinetic energy per mass of a particle moving at c, in energy units
    const double c = units.sound_speed(gamma, u);
    EXPECT_NEAR(0.5 * s.mvv2e * c * c, 0.5 * gamma * (gamma - 1.0) * u, 1e-14 * u) << s.name;
    EXPECT_NEAR(units.speed_squared(units.specific_energy(c * c)), c * c, 1e-14 * c * c) << s.name;
  }
}

// a kick of fix sph: v += ftm2v f/m dt, esph += dt ftm2v desph; with the pair's rate
// of energy -f.v (v the mean velocity of the kick) handed over as
// esph_rate_for_fix_sph(-f.v), the thermal energy loses exactly what the kinetic
// energy mvv2e m v^2/2 gains, in every style (also electron, whose mvv2e ftm2v is
// not exactly 1: both energies carry the same product)
TEST(Units, ThermalEnergyBalancesKineticEnergy)
{
  const double m = 2.5, v = 0.7, f = -1.3, dt = 1e-3;
  for (const auto &s : STYLES) {
    const Units units{s.mvv2e, s.ftm2v};
    const double dv    = s.ftm2v * f / m * dt;
    const double vmean = v + 0.5 * dv;
    const double dke   = s.mvv2e * m * dv * vmean;    // mvv2e m ((v+dv)^2 - v^2) / 2
    const double desph = dt * units.esph_rate(units.esph_rate_for_fix_sph(-f * vmean));
    EXPECT_NEAR(dke + desph, 0.0, 1e-12 * std::fabs(dke)) << s.name;
  }
}

}    // namespace
