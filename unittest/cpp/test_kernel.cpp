// Unit tests of the SPH-DI kernels (src/SPH-DI/sphdi_kernel.h): normalisation,
// derivatives against finite differences, the Thomas & Couchman gradient.
#include "sphdi_formulation.h"
#include "sphdi_kernel.h"
#include "sphdi_units.h"
#include "sphdi_viscosity.h"

#include <gtest/gtest.h>

#include <cmath>
#include <tuple>
#include <vector>

using SPHDI::Kernel;
using SPHDI::KernelType;

namespace {

// integral of W over the plane (2-D) or space (3-D), composite Simpson in r with
// nodes on the spline break points
double integral(const Kernel &k, double h)
{
  const int n       = 20000;    // even
  const double rmax = Kernel::support * h;
  const double dr   = rmax / n;
  double sum        = 0.0;
  for (int i = 0; i <= n; i++) {
    const double r     = i * dr;
    const double shell = k.dim() == 3 ? 4.0 * SPHDI::PI * r * r : 2.0 * SPHDI::PI * r;
    const double wgt   = (i == 0 || i == n) ? 1.0 : (i % 2 ? 4.0 : 2.0);
    sum += wgt * shell * k.W(r, h);
  }
  return sum * dr / 3.0;
}

class KernelTest : public ::testing::TestWithParam<std::tuple<KernelType, int>> {};

TEST_P(KernelTest, NormalisedToOne)
{
  const auto [type, dim] = GetParam();
  for (double h : {0.3, 1.0, 2.7}) {
    Kernel k(type, dim, false);
    EXPECT_NEAR(integral(k, h), 1.0, 1e-6) << Kernel::name(type) << " dim " << dim << " h " << h;
  }
}

TEST_P(KernelTest, DerivativesMatchFiniteDifferences)
{
  const auto [type, dim] = GetParam();
  Kernel k(type, dim, false);
  const double h = 0.8;
  for (double s = 0.05; s < 1.99; s += 0.0731) {
    const double r     = s * h;
    const double e     = 1e-6;
    const double fd_r  = (k.W(r + e, h) - k.W(r - e, h)) / (2 * e);
    const double fd_h  = (k.W(r, h + e) - k.W(r, h - e)) / (2 * e);
    const double scale = k.sigma() / std::pow(h, dim + 1);
    EXPECT_NEAR(k.dWdr(r, h), fd_r, 1e-6 * scale) << "s = " << s;
    EXPECT_NEAR(k.dWdh(r, h), fd_h, 1e-6 * scale) << "s = " << s;
  }
  // compact support: W and its derivatives vanish at and beyond 2h
  EXPECT_EQ(k.W(2.0 * h, h), 0.0);
  EXPECT_EQ(k.dWdr(2.5 * h, h), 0.0);
  EXPECT_EQ(k.dWdh(2.0 * h, h), 0.0);
}

// the branch-free shape of the vectorised loops (w and dw/ds at once, the pieces
// selected) gives the values of the scalar w(s) and dw(s) to the bit, on both
// sides of every break point (s = 1 of the cubic spline, 2/3 of TC92) and of the
// support; so do the force gradients with and without TC92
template <KernelType T> void expect_branch_free_shape_exact()
{
  using S = SPHDI::Shape<T>;
  std::vector<double> s_values;
  for (double s = 0.0; s < 2.6; s += 0.00137) s_values.push_back(s);
  for (double b : {2.0 / 3.0, 1.0, 2.0})
    for (double s = std::nextafter(b, 0.0), k = 0; k < 3; k++, s = std::nextafter(s, 3.0))
      s_values.push_back(s);
  for (double s : s_values) {
    double w = -1.0, dw = -1.0;
    S::w_dw(s, w, dw);
    EXPECT_EQ(w, S::w(s)) << Kernel::name(T) << " s = " << s;
    EXPECT_EQ(dw, S::dw(s)) << Kernel::name(T) << " s = " << s;
    EXPECT_EQ((SPHDI::gradient_shape_select<T, false>(s)), (SPHDI::gradient_shape<T, false>(s)))
        << Kernel::name(T) << " s = " << s;
    EXPECT_EQ((SPHDI::gradient_shape_select<T, true>(s)), (SPHDI::gradient_shape<T, true>(s)))
        << Kernel::name(T) << " s = " << s;
  }
}

TEST(KernelShape, BranchFreeEqualsScalar)
{
  expect_branch_free_shape_exact<KernelType::CUBIC>();
  expect_branch_free_shape_exact<KernelType::WENDLAND_C2>();
  expect_branch_free_shape_exact<KernelType::WENDLAND_C4>();
}

INSTANTIATE_TEST_SUITE_P(AllKernels, KernelTest,
                         ::testing::Combine(::testing::Values(KernelType::CUBIC,
                                                              KernelType::WENDLAND_C2,
                                                              KernelType::WENDLAND_C4),
                                            ::testing::Values(2, 3)));

TEST(ThomasCouchman, GradientConstantInsideTwoThirds)
{
  for (int dim : {2, 3}) {
    Kernel tc(KernelType::CUBIC, dim, true);
    Kernel exact(KernelType::CUBIC, dim, false);
    const double h  = 1.3;
    const double g0 = tc.dWdr(1e-9 * h, h);
    EXPECT_NEAR(g0, -tc.sigma() / std::pow(h, dim + 1), 1e-15);
    for (double s = 0.0; s < 2.0 / 3.0; s += 0.01) EXPECT_DOUBLE_EQ(tc.dWdr(s * h, h), g0);
    // continuous at s = 2/3 and unchanged outside
    EXPECT_NEAR(exact.dWdr(2.0 / 3.0 * h, h), g0, 1e-14);
    for (double s = 0.67; s < 2.0; s += 0.05)
      EXPECT_DOUBLE_EQ(tc.dWdr(s * h, h), exact.dWdr(s * h, h));
    // W itself and dW/dh are untouched
    for (double s = 0.0; s < 2.0; s += 0.1) {
      EXPECT_DOUBLE_EQ(tc.W(s * h, h), exact.W(s * h, h));
      EXPECT_DOUBLE_EQ(tc.dWdh(s * h, h), exact.dWdh(s * h, h));
    }
  }
  // TC92 is a cubic-spline construction: other kernels ignore the request
  EXPECT_FALSE(Kernel(KernelType::WENDLAND_C2, 3, true).tc92());
}

TEST(KernelNames, RoundTrip)
{
  for (auto t : {KernelType::CUBIC, KernelType::WENDLAND_C2, KernelType::WENDLAND_C4})
    EXPECT_EQ(Kernel::parse(Kernel::name(t)), t);
  EXPECT_THROW(Kernel::parse("gaussian"), std::invalid_argument);
  EXPECT_THROW(Kernel(KernelType::CUBIC, 1, false), std::invalid_argument);
}

// The two schemes agree where they must: equal masses and uniform u make every
// DISPH quantity the SSPH one (doc/theory.md, section 5).
TEST(Formulation, DisphEqualsSsphForUniformState)
{
  const SPHDI::Scheme ssph{SPHDI::Formulation::SSPH}, disph{SPHDI::Formulation::DISPH};
  const double m = 0.3, u = 1.7, gamma = 5.0 / 3.0, esph = m * u;
  const double rho = 2.2, drho_dh = -4.1, h = 0.12;    // an SSPH density sum
  const double n = rho / m, dn_dh = drho_dh / m;       // the number density sum
  const double P = (gamma - 1.0) * rho * u, dP_dh = (gamma - 1.0) * u * drho_dh;
  EXPECT_NEAR(ssph.pressure(rho, m, esph, gamma), disph.pressure(P, m, esph, gamma), 1e-14);
  EXPECT_NEAR(ssph.mass_density(rho, m, esph, gamma), disph.mass_density(P, m, esph, gamma), 1e-14);
  // f_ij = 1 - (xt_j/x_j) A_i
  const double A_s = SPHDI::Scheme::grad_h_factor(3, h, drho_dh, rho, drho_dh);
  const double A_d = SPHDI::Scheme::grad_h_factor(3, h, dP_dh, n, dn_dh);
  const double f_s = 1.0 - ssph.constraint_weight(m) / ssph.volume_weight(m, esph, gamma) * A_s;
  const double f_d = 1.0 - disph.constraint_weight(m) / disph.volume_weight(m, esph, gamma) * A_d;
  EXPECT_NEAR(f_s, f_d, 1e-14);
  EXPECT_NEAR(f_s, 1.0 / (1.0 + h / (3.0 * rho) * drho_dh), 1e-14);
}

// exponent auto C: the weights ((gamma-1) m u)^k of a gas whose energies span a
// factor R span exactly C when R > C, and k = 1 (plain DISPH) otherwise
TEST(Formulation, ExponentForContrast)
{
  using SPHDI::Scheme;
  EXPECT_EQ(Scheme::exponent_for_contrast(1.0, 100.0), 1.0);
  EXPECT_EQ(Scheme::exponent_for_contrast(100.0, 100.0), 1.0);
  EXPECT_EQ(Scheme::exponent_for_contrast(50.0, 100.0), 1.0);
  for (double R : {1.0e3, 5.7e9, 1.0e100}) {
    const double k = Scheme::exponent_for_contrast(R, 100.0);
    EXPECT_GT(k, 0.0);
    EXPECT_LT(k, 1.0);
    EXPECT_NEAR(std::pow(R, k), 100.0, 1e-10 * 100.0) << R;
  }
  EXPECT_NEAR(Scheme::exponent_for_contrast(1.0e6, 100.0), 1.0 / 3.0, 1e-15);
}

TEST(Viscosity, SignalVelocityAndSwitch)
{
  SPHDI::Viscosity visc;
  EXPECT_EQ(visc.pi_ij(1.0, 1.0, 0.5, 1.0, 1.0, 1.0), 0.0);    // receding: none
  // Pi = -alpha (c_i + c_j - beta w) w / (2 rhobar)
  EXPECT_NEAR(visc.pi_ij(1.0, 2.0, -0.5, 1.0, 3.0, 0.5), 0.5 * (3.0 + 1.5) * 0.5 / 4.0, 1e-15);
  EXPECT_NEAR(SPHDI::balsara_switch(2.0, 0.0, 1.0, 1.0), 2.0 / (2.0 + 1e-4), 1e-15);
  EXPECT_NEAR(SPHDI::balsara_switch(0.0, 5.0, 1.0, 1.0), 0.0, 1e-15);
  EXPECT_NEAR(SPHDI::Units{}.sound_speed(1.4, 2.5), 1.0 * std::sqrt(1.4), 1e-15);
}

}    // namespace
