// The density unit: the smoothing-length solve and the SPH sums of one particle
// (sphdi_density.h), without LAMMPS.
#include "sphdi_density.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <vector>

using namespace SPHDI;

namespace {

// neighbors of a particle at the origin given as offsets; gather() keeps their
// order (as the support list's does) and records the radii it was asked for
struct OffsetSource final : CandidateSource {
  std::vector<std::array<double, 3>> offsets;
  std::vector<double> xt;    // per neighbor; the particle itself is index `self()`
  std::vector<double> asked;
  int self() const { return static_cast<int>(offsets.size()); }
  void gather(double radius, Candidates &out) override
  {
    out.reserve(self());
    int n = 0;
    for (int j = 0; j < self(); j++) {
      const auto &d  = offsets[j];
      const double r = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
      if (r >= radius) continue;
      out.index[n] = j;
      out.r[n]     = r;
      out.xt[n]    = xt[j];
      n++;
    }
    out.count  = n;
    out.radius = radius;
    asked.push_back(radius);
  }
};

// the simple cubic lattice of spacing a around the origin, out to `reach`
OffsetSource cubic_lattice(double a, double reach, double scale = 1.0)
{
  OffsetSource src;
  const int m = static_cast<int>(reach / a) + 1;
  for (int i = -m; i <= m; i++)
    for (int j = -m; j <= m; j++)
      for (int k = -m; k <= m; k++) {
        if (i == 0 && j == 0 && k == 0) continue;
        const std::array<double, 3> d = {scale * a * i, scale * a * j, scale * a * k};
        if (std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) < scale * reach)
          src.offsets.push_back(d);
      }
  src.xt.assign(src.offsets.size() + 1, 1.0);
  return src;
}

// N(h) = V_3 (2h)^3 yt / xt_i by direct summation of W
double measure_brute(const Kernel &k, const OffsetSource &src, double h)
{
  double yt = src.xt[src.self()] * k.W(0.0, h);
  for (int j = 0; j < src.self(); j++) {
    const auto &d = src.offsets[j];
    yt += src.xt[j] * k.W(std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]), h);
  }
  return unit_ball_volume(3) * ipow(Kernel::support * h, 3) * yt / src.xt[src.self()];
}

struct Solve {
  SmoothingSolution s;
  Candidates cand;
};

Solve solve(const Kernel &k, const SmoothingTarget &t, OffsetSource &src, double h_start,
            double first_radius, const std::vector<double> &x)
{
  Solve out;
  src.gather(first_radius, out.cand);
  out.s = solve_smoothing_length(k, t, h_start, x[src.self()], src.xt[src.self()], src, out.cand,
                                 SumWeights{x.data(), src.xt.data()});
  return out;
}

const Kernel CUBIC(KernelType::CUBIC, 3, false);
constexpr double NNGB = 50.0, TOL = 1.0e-4;
// the lattice's number density 1: N = V_3 (2h)^3 n gives h = (NNGB / V_3)^(1/3) / 2
const double H_ANALYTIC = 0.5 * std::cbrt(NNGB / unit_ball_volume(3));

}    // namespace

// on a uniform lattice the solve meets the constraint to tol, and the SPH density
// at that h is the lattice's to its discreteness error: h converges to the analytic
// (NNGB / (V_3 n))^(1/3) / 2 as NNGB grows. For the cubic spline on a simple cubic
// lattice |n_SPH / n - 1| is 4e-3 at NNGB 50 and 2.3e-4 at 400: h is off by a third of
// it, plus up to tol/3 from the tolerance
TEST(Density, UniformLatticeConvergesToAnalyticH)
{
  struct Case {
    double nngb, h_error, n_error;
  };
  for (const Case c : {Case{50.0, 1.5e-3, 5.0e-3}, Case{400.0, 1.5e-4, 3.0e-4}}) {
    const double h_analytic = 0.5 * std::cbrt(c.nngb / unit_ball_volume(3));
    const double hcap       = 1.6 * h_analytic;
    OffsetSource src        = cubic_lattice(1.0, 2.0 * hcap + 0.5);
    const std::vector<double> x(src.self() + 1, 1.0);
    const SmoothingTarget target{c.nngb, TOL, 0.0, hcap, 50};
    for (double start : {0.5, 0.9, 1.3, 1.6}) {
      const Solve r = solve(CUBIC, target, src, start * h_analytic, 2.0 * hcap, x);
      EXPECT_EQ(r.s.status, SmoothingStatus::CONVERGED) << "start " << start;
      EXPECT_LE(std::fabs(measure_brute(CUBIC, src, r.s.h) - c.nngb), TOL * c.nngb)
          << "start " << start;
      EXPECT_NEAR(r.s.h / h_analytic, 1.0, c.h_error) << "NNGB " << c.nngb << " start " << start;
      EXPECT_NEAR(r.s.sums.number_density, 1.0, c.n_error)
          << "NNGB " << c.nngb << " start " << start;
      EXPECT_LE(r.s.evaluations, 6) << "start " << start;
    }
  }
}

// the sums against direct summation with W and dW/dh, with unequal x_j (DISPH's
// volume weights) and xt_j = 1; A = (h/(3 yt) dy/dh) / (1 + h/(3 yt) dyt/dh)
TEST(Density, SumsMatchDirectSummation)
{
  OffsetSource src = cubic_lattice(1.0, 3.0);
  std::vector<double> x(src.self() + 1);
  for (int j = 0; j <= src.self(); j++) x[j] = 1.0 + 0.5 * std::sin(0.7 * j);
  Candidates cand;
  src.gather(3.0, cand);
  const double h = 1.2;
  const ParticleSums s =
      particle_sums(CUBIC, h, x[src.self()], 1.0, cand, {x.data(), src.xt.data()});
  double n = CUBIC.W(0.0, h), y = x[src.self()] * CUBIC.W(0.0, h);
  double dy = x[src.self()] * CUBIC.dWdh(0.0, h), dyt = CUBIC.dWdh(0.0, h);
  int inside = 0;
  for (int k = 0; k < cand.count; k++) {
    n += CUBIC.W(cand.r[k], h);
    y += x[cand.index[k]] * CUBIC.W(cand.r[k], h);
    dy += x[cand.index[k]] * CUBIC.dWdh(cand.r[k], h);
    dyt += CUBIC.dWdh(cand.r[k], h);
    inside += cand.r[k] < Kernel::support * h;
  }
  EXPECT_NEAR(s.number_density, n, 1e-14 * n);
  EXPECT_NEAR(s.yt, n, 1e-14 * n);
  EXPECT_NEAR(s.y, y, 1e-14 * y);
  const double a = h / (3.0 * n);
  EXPECT_NEAR(s.grad_h_factor, a * dy / (1.0 + a * dyt), 1e-12);
  EXPECT_EQ(s.neighbors, inside);
  EXPECT_NEAR(s.measure, unit_ball_volume(3) * ipow(2.0 * h, 3) * n, 1e-12 * s.measure);
  // dN/dh against a central difference of the measure
  const double eps = 1.0e-6;
  const double fd =
      (measure_brute(CUBIC, src, h + eps) - measure_brute(CUBIC, src, h - eps)) / (2 * eps);
  EXPECT_NEAR(s.dmeasure, fd, 1e-6 * std::fabs(fd));
}

// hmin is a floor: a particle whose solution lies below it is held there with
// N > NNGB, and its h does not depend on the positions: A = 0
TEST(Density, FloorHoldsHminWithZeroGradH)
{
  OffsetSource src = cubic_lattice(1.0, 4.0);
  const std::vector<double> x(src.self() + 1, 1.0);
  const double hmin = 1.3 * H_ANALYTIC;
  for (double start : {0.5, 1.0, 1.8}) {
    const Solve r = solve(CUBIC, {NNGB, TOL, hmin, 1.9, 50}, src, start, 3.8, x);
    EXPECT_EQ(r.s.status, SmoothingStatus::FLOOR) << "start " << start;
    EXPECT_EQ(r.s.h, hmin);
    EXPECT_GT(r.s.residual, TOL * NNGB);
    EXPECT_EQ(r.s.sums.grad_h_factor, 0.0);
    EXPECT_NEAR(r.s.sums.measure, measure_brute(CUBIC, src, hmin), 1e-12 * NNGB);
  }
}

// hcap is a cap: a particle whose solution lies above it is held there (A = 0),
// and the h it needs is extrapolated with N ~ h^3 from N(hcap)
TEST(Density, CapHoldsHcapAndEstimatesTheNeededH)
{
  OffsetSource src = cubic_lattice(1.0, 4.0);
  const std::vector<double> x(src.self() + 1, 1.0);
  const double hcap = 0.85 * H_ANALYTIC;
  for (double start : {0.3, 0.9, 1.5}) {
    const Solve r = solve(CUBIC, {NNGB, TOL, 0.0, hcap, 50}, src, start, 2 * hcap, x);
    EXPECT_EQ(r.s.status, SmoothingStatus::CAP) << "start " << start;
    EXPECT_EQ(r.s.h, hcap);
    EXPECT_EQ(r.s.sums.grad_h_factor, 0.0);
    EXPECT_LT(r.s.sums.measure, NNGB);
    const double expected = hcap * std::cbrt(NNGB / measure_brute(CUBIC, src, hcap));
    EXPECT_NEAR(r.s.h_needed, expected, 1e-12 * expected);
    EXPECT_NEAR(r.s.h_needed / H_ANALYTIC, 1.0, 0.03);    // N ~ h^3 on a uniform lattice
    for (double radius : src.asked) EXPECT_LE(radius, Kernel::support * hcap);
  }
}

// where N(h) is nearly flat and then steep (all neighbors on one shell), Newton
// steps leave the bracket: the bisection fallback still finds the one root from
// every start, to the tolerance
TEST(Density, BracketFallbackConvergesOnAShell)
{
  OffsetSource src;
  const int shell = 200;
  for (int k = 0; k < shell; k++) {    // a Fibonacci sphere of radius 1
    const double z = 1.0 - (2.0 * k + 1.0) / shell, rho = std::sqrt(1.0 - z * z);
    const double phi = k * PI * (3.0 - std::sqrt(5.0));
    src.offsets.push_back({rho * std::cos(phi), rho * std::sin(phi), z});
  }
  src.xt.assign(shell + 1, 1.0);
  const std::vector<double> x(shell + 1, 1.0);
  // NNGB reached just past 2h = 1, where W(1, h) rises from 0 as (2 - 1/h)^3
  const double nngb = 40.0;
  const SmoothingTarget target{nngb, TOL, 0.0, 5.0, 50};
  double h_first = 0.0;
  for (double start : {0.05, 0.3, 0.49, 0.5001, 0.6, 1.0, 2.0, 5.0}) {
    const Solve r = solve(CUBIC, target, src, start, 10.0, x);
    ASSERT_EQ(r.s.status, SmoothingStatus::CONVERGED) << "start " << start;
    EXPECT_LE(std::fabs(measure_brute(CUBIC, src, r.s.h) - nngb), TOL * nngb) << "start " << start;
    EXPECT_GT(r.s.h, 0.5);
    if (h_first == 0.0) h_first = r.s.h;
    // N is strictly increasing at the root: every start finds the same h
    EXPECT_NEAR(r.s.h, h_first, 1e-3 * h_first) << "start " << start;
  }
}

// an iterate whose support reaches beyond the candidates gathered asks the source
// for the rest (up to 2 hcap): the result is that of a solve given them all at once
TEST(Density, GathersMoreCandidatesWhenTheSupportOutgrowsThem)
{
  OffsetSource src = cubic_lattice(1.0, 4.0);
  std::vector<double> x(src.self() + 1);
  for (int j = 0; j <= src.self(); j++) x[j] = 1.0 + 0.3 * std::cos(1.3 * j);
  const SmoothingTarget target{NNGB, TOL, 0.0, 1.9, 50};
  const Solve all = solve(CUBIC, target, src, 0.8, 3.8, x);
  src.asked.clear();
  const Solve few = solve(CUBIC, target, src, 0.8, 1.7, x);    // 2 H_ANALYTIC = 2.29 > 1.7
  ASSERT_EQ(src.asked.size(), 2u);
  EXPECT_EQ(src.asked[1], 3.8);
  EXPECT_EQ(few.s.h, all.s.h);
  EXPECT_EQ(few.s.sums.y, all.s.sums.y);
  EXPECT_EQ(few.s.sums.grad_h_factor, all.s.sums.grad_h_factor);
  EXPECT_EQ(few.s.evaluations, all.s.evaluations);
}

// the predicted start: in a homologous compression v = -eps x the constraint gives
// d ln h/dt = -eps exactly (N(h, t) = N(h / (1 - eps t))), and the solve of the
// compressed lattice from the predicted h needs one evaluation, from the old h more
TEST(Density, PredictedStartFollowsAHomologousCompression)
{
  OffsetSource src = cubic_lattice(1.0, 4.0);
  const std::vector<double> x(src.self() + 1, 1.0);
  const SmoothingTarget target{NNGB, TOL, 0.0, 1.9, 50};
  // the present h to round-off, so that only the prediction's error remains
  const Solve now = solve(CUBIC, {NNGB, 1e-13, 0.0, 1.9, 50}, src, 1.0, 3.8, x);
  ASSERT_EQ(now.s.status, SmoothingStatus::CONVERGED);
  const double eps = 0.5, h = now.s.h;
  // dyt/dt at fixed h: sum_j xt_j dW/dr (v_ij . r_ij) / r with v_ij . r_ij = -eps r^2
  double dyt_dt = 0.0;
  for (int k = 0; k < now.cand.count; k++) {
    const double r = now.cand.r[k];
    if (r >= Kernel::support * h) continue;
    dyt_dt += CUBIC.sigma() / ipow(h, 4) * Shape<KernelType::CUBIC>::dw(r / h) / r * (-eps * r * r);
  }
  const double rate = flow_rate_of_log_h(now.s, NNGB, dyt_dt);
  EXPECT_NEAR(rate, -eps, 1e-12 * eps);

  const double dt = 0.01, shrink = 1.0 - eps * dt;
  OffsetSource compressed = cubic_lattice(1.0, 4.0, shrink);
  const double bound      = std::log1p(0.05);
  RateHistory history;
  history.rate           = rate;
  const double predicted = predicted_h(h, history, 0.0, 0.0, dt, bound);
  EXPECT_NEAR(predicted / h, std::exp(-eps * dt), 1e-15);
  const Solve from_predicted = solve(CUBIC, target, compressed, predicted, 3.8, x);
  const Solve from_old       = solve(CUBIC, target, compressed, h, 3.8, x);
  EXPECT_EQ(from_predicted.s.evaluations, 1);
  EXPECT_GE(from_old.s.evaluations, 2);
  // the compressed lattice's h is shrink h (to the tolerance: dh/h <= tol/3); the
  // prediction exp(-eps dt) is off by (eps dt)^2/2 = 1.25e-5, 3.75e-5 in N < tol
  EXPECT_NEAR(from_predicted.s.h / (shrink * h), 1.0, TOL);
  // the change of ln h is bounded, and a held h (floor, cap) has no rate
  history.rate = -100.0;
  EXPECT_DOUBLE_EQ(predicted_h(h, history, 0.0, 0.0, dt, bound), h / 1.05);
  SmoothingSolution held = now.s;
  held.status            = SmoothingStatus::FLOOR;
  EXPECT_EQ(flow_rate_of_log_h(held, NNGB, dyt_dt), 0.0);
}

// errors of the prediction at steps dt and dt / 2: the present one falls by 2^4
// (order three), the version before by 2^3 (order two), within 2 width and width,
// and the present one is below `below` times the one before at dt
static void expect_third_against_second_order(double coarse, double fine, double old_coarse,
                                              double old_fine, double width, double below)
{
  EXPECT_NEAR(coarse / fine, 16.0, 2.0 * width);
  EXPECT_NEAR(old_coarse / old_fine, 8.0, width);
  EXPECT_LT(coarse, below * old_coarse);
}

// the history of the rate: in a homologous expansion x = a(t) x0 with a = 1 + t, h
// follows a, ln h = ln a, its rate 1/a. Given the rates at the solves, the predicted
// change of ln h over the next step is off by O(dt^4) (order 3: halving the steps
// divides the error by 16), with unequal steps too; the prediction of the version
// before (the rate at the middle of the step from the last two rates, r + dt d1/2)
// is off by O(dt^3) (a factor of 8)
TEST(Density, PredictionOfLogHIsOfOrderThree)
{
  auto log_a = [](double t) {
    return std::log1p(t);
  };
  auto rate = [](double t) {
    return 1.0 / (1.0 + t);
  };
  const double steps[3] = {1.0, 0.7, 1.3};    // the last three steps and the next, in dt
  auto errors           = [&](double dt, double &old_error) {
    RateHistory history;    // the first solve: its rate, no earlier one
    double t     = 0.0;
    history.rate = rate(t);
    for (double f : steps) {
      t += f * dt;
      history.advance(rate(t), f * dt);
    }
    const double next = 0.9 * dt;
    old_error =
        std::fabs(next * (history.rate + 0.5 * next * (rate(t) - rate(t - 1.3 * dt)) / (1.3 * dt)) -
                            (log_a(t + next) - log_a(t)));
    return std::fabs(history.log_h_change(next) - (log_a(t + next) - log_a(t)));
  };
  double old_coarse, old_fine;
  const double coarse = errors(0.01, old_coarse), fine = errors(0.005, old_fine);
  expect_third_against_second_order(coarse, fine, old_coarse, old_fine, 1.0, 0.1);

  // a long step predicted in parts (a particle that is not solved for a while)
  // moves ln h by the integral over the whole: the parts add up to round-off
  RateHistory history;
  history.rate    = 0.3;
  history.d1      = -0.2;
  history.d2      = 0.5;
  history.span    = 0.1;
  const double h0 = 2.0, bound = std::log1p(0.05), newton = 3.0e-5;
  double h = h0, elapsed = 0.0;
  for (int k = 0; k < 8; k++) {
    h = predicted_h(h, history, newton, elapsed, 0.025, bound);
    elapsed += 0.025;
  }
  // the Newton step of the last solve is taken once, in the first part
  EXPECT_NEAR(std::log(h / h0), history.log_h_change(0.2) + newton, 1e-15);
}

// the same through the solve: a lattice expanding homologously, x = a(t) x0 with
// a = 1 + t (v_ij . r_ij = r_ij^2 / a), solved to round-off at the solves' times; the
// rates of flow_rate_of_log_h are 1/a, and the h predicted from them for the next
// solve is off by O(dt^4), the prediction of the version before by O(dt^3)
TEST(Density, PredictedHOfAnExpandingLatticeIsOfOrderThree)
{
  const SmoothingTarget exact{NNGB, 1e-13, 0.0, 3.0, 50};
  auto solved = [&](double t, double &rate) {
    const double a   = 1.0 + t;
    OffsetSource src = cubic_lattice(1.0, 4.0, a);
    const std::vector<double> x(src.self() + 1, 1.0);
    const Solve r = solve(CUBIC, exact, src, H_ANALYTIC * a, 4.0 * a, x);
    EXPECT_EQ(r.s.status, SmoothingStatus::CONVERGED);
    const double h = r.s.h;
    double dyt_dt  = 0.0;
    for (int k = 0; k < r.cand.count; k++) {
      const double rk = r.cand.r[k];
      if (rk >= Kernel::support * h) continue;
      dyt_dt +=
          CUBIC.sigma() / ipow(h, 4) * Shape<KernelType::CUBIC>::dw(rk / h) / rk * (rk * rk / a);
    }
    rate = flow_rate_of_log_h(r.s, NNGB, dyt_dt);
    EXPECT_NEAR(rate, 1.0 / a, 1e-10);
    return std::log(h);
  };
  const double steps[3] = {1.0, 0.7, 1.3};
  auto errors           = [&](double dt, double &old_error) {
    RateHistory history;
    double t = 0.0, rate, last_rate = 0.0;
    double log_h = solved(t, rate);
    history.rate = rate;
    for (double f : steps) {
      t += f * dt;
      last_rate = history.rate;
      log_h     = solved(t, rate);
      history.advance(rate, f * dt);
    }
    const double next = 0.9 * dt, log_h_next = solved(t + next, rate);
    old_error = std::fabs(
        log_h + next * (history.rate + 0.5 * next * (history.rate - last_rate) / (1.3 * dt)) -
        log_h_next);
    return std::fabs(log_h + history.log_h_change(next) - log_h_next);
  };
  double old_coarse, old_fine;
  const double coarse = errors(0.02, old_coarse), fine = errors(0.01, old_fine);
  expect_third_against_second_order(coarse, fine, old_coarse, old_fine, 1.5, 0.2);
}

// the Newton step past the accepted h points to the root: from an h accepted inside
// the tolerance, h exp(step) has a residual smaller by orders of magnitude
TEST(Density, NewtonStepPointsToTheRoot)
{
  OffsetSource src = cubic_lattice(1.0, 4.0);
  const std::vector<double> x(src.self() + 1, 1.0);
  const Solve exact = solve(CUBIC, {NNGB, 1e-13, 0.0, 1.9, 50}, src, 1.0, 3.8, x);
  ASSERT_EQ(exact.s.status, SmoothingStatus::CONVERGED);
  // accepted at the first evaluation, 2e-5 off in h (6e-5 in N: inside TOL)
  const double start   = exact.s.h * (1.0 + 2.0e-5);
  const Solve accepted = solve(CUBIC, {NNGB, TOL, 0.0, 1.9, 50}, src, start, 3.8, x);
  ASSERT_EQ(accepted.s.evaluations, 1);
  ASSERT_GT(std::fabs(accepted.s.residual), 1e-2 * TOL * NNGB);
  const double residual  = std::fabs(accepted.s.residual);
  const double corrected = accepted.s.h * std::exp(log_h_newton_step(accepted.s, 0.1 * residual));
  EXPECT_LT(std::fabs(corrected / exact.s.h - 1.0), 1e-3 * std::fabs(start / exact.s.h - 1.0));
  // a residual below the threshold, or an h held, is not stepped past
  EXPECT_EQ(log_h_newton_step(accepted.s, 2.0 * residual), 0.0);
  SmoothingSolution held = accepted.s;
  held.status            = SmoothingStatus::CAP;
  EXPECT_EQ(log_h_newton_step(held, 0.0), 0.0);
}

// the sums returned are those at the returned h, however the solve ended: converged
// at the first evaluation or after several, stopped by maxiter between iterates
// (the last iterate is summed), at the cap or the floor (A then 0)
TEST(Density, ReturnedSumsAreTheSumsAtTheReturnedH)
{
  OffsetSource src = cubic_lattice(1.0, 4.0);
  std::vector<double> x(src.self() + 1);
  for (int j = 0; j <= src.self(); j++) x[j] = 1.0 + 0.3 * std::cos(1.3 * j);
  struct Case {
    SmoothingTarget target;
    double start;
    SmoothingStatus status;
  };
  const Case cases[] = {
      {{NNGB, TOL, 0.0, 1.9, 50}, 0.8, SmoothingStatus::CONVERGED},
      {{NNGB, 1e-13, 0.0, 1.9, 2}, 0.8, SmoothingStatus::NOT_CONVERGED},
      {{NNGB, TOL, 0.0, 0.85 * H_ANALYTIC, 50}, 0.5, SmoothingStatus::CAP},
      {{NNGB, TOL, 1.3 * H_ANALYTIC, 1.9, 50}, 1.0, SmoothingStatus::FLOOR},
  };
  for (const Case &c : cases) {
    const Solve r = solve(CUBIC, c.target, src, c.start, 3.8, x);
    ASSERT_EQ(r.s.status, c.status);
    const ParticleSums at_h =
        particle_sums(CUBIC, r.s.h, x[src.self()], 1.0, r.cand, {x.data(), src.xt.data()});
    EXPECT_EQ(r.s.sums.y, at_h.y);
    EXPECT_EQ(r.s.sums.yt, at_h.yt);
    EXPECT_EQ(r.s.sums.number_density, at_h.number_density);
    EXPECT_EQ(r.s.sums.neighbors, at_h.neighbors);
    const bool held = c.status == SmoothingStatus::CAP || c.status == SmoothingStatus::FLOOR;
    EXPECT_EQ(r.s.sums.grad_h_factor, held ? 0.0 : at_h.grad_h_factor);
    if (c.status == SmoothingStatus::NOT_CONVERGED) EXPECT_EQ(r.s.evaluations, 2);
  }
}
