/* SPH-DI density unit (see sphdi_density.h). */
#include "sphdi_density.h"

#include "sphdi_formulation.h"

namespace SPHDI {

namespace {
  // the candidates' terms of the sums at 1/h (self excluded): one branch-free pass
  // (Shape::w_dw), vectorised with the sums reduced in lanes
  struct RawSums {
    double n = 0.0, yt = 0.0, dyt = 0.0, y = 0.0, dy = 0.0, inside = 0.0;
  };
  template <KernelType T>
  RawSums candidate_sums(int dim, double hinv, const Candidates &cand, const double *xw)
  {
    const int *cj    = cand.index.data();
    const double *cr = cand.r.data(), *cxt = cand.xt.data();
    const double d = dim;
    double n = 0.0, yt = 0.0, dyt = 0.0, y = 0.0, dy = 0.0, inside = 0.0;
#pragma omp simd reduction(+ : n, yt, dyt, y, dy, inside)
    for (int k = 0; k < cand.count; k++) {
      const double s = cr[k] * hinv;
      double wk, dwk;
      Shape<T>::w_dw(s, wk, dwk);
      const double dk = d * wk + s * dwk;    // 0 outside the support, as wk
      const double x = xw[cj[k]], xt = cxt[k];
      n += wk;
      yt += xt * wk;
      dyt += xt * dk;
      y += x * wk;
      dy += x * dk;
      inside += s < Kernel::support ? 1.0 : 0.0;
    }
    RawSums out;
    out.n      = n;
    out.yt     = yt;
    out.dyt    = dyt;
    out.y      = y;
    out.dy     = dy;
    out.inside = inside;
    return out;
  }
}    // namespace

ParticleSums particle_sums(const Kernel &kernel, double h, double x_i, double xt_i,
                           const Candidates &cand, const SumWeights &weights)
{
  const int dim     = kernel.dim();
  const double hinv = 1.0 / h;
  const double w0   = kernel.w(0.0);
  const RawSums c   = with_kernel_type(kernel.type(), [&](auto kernel_type) {
    return candidate_sums<decltype(kernel_type)::value>(dim, hinv, cand, weights.x);
  });
  // self terms (s = 0): dW/dh = -sigma h^-(D+1) D w(0)
  const double sum_n = w0 + c.n, sum_yt = xt_i * w0 + c.yt, sum_dyt = xt_i * dim * w0 + c.dyt;
  const double sum_y = x_i * w0 + c.y, sum_dy = x_i * dim * w0 + c.dy;
  const double wnorm = kernel.sigma() * ipow(hinv, dim);
  const double dnorm = -kernel.sigma() * ipow(hinv, dim + 1);
  ParticleSums out;
  out.number_density = wnorm * sum_n;
  out.yt             = wnorm * sum_yt;
  out.y              = wnorm * sum_y;
  out.grad_h_factor  = Scheme::grad_h_factor(dim, h, dnorm * sum_dy, out.yt, dnorm * sum_dyt);
  out.neighbors      = c.inside;
  // N = V_D (2h)^D yt / xt_i, dN/dh = V_D 2^D (D h^(D-1) yt + h^D dyt/dh) / xt_i
  const double ball = unit_ball_volume(dim) * ipow(Kernel::support * h, dim);
  out.dmeasure      = ball * (dim * out.yt * hinv + dnorm * sum_dyt) / xt_i;
  out.measure       = ball * out.yt / xt_i;
  return out;
}

SmoothingSolution solve_smoothing_length(const Kernel &kernel, const SmoothingTarget &target,
                                         double h_start, double x_i, double xt_i,
                                         CandidateSource &source, Candidates &cand,
                                         const SumWeights &weights)
{
  const int dim     = kernel.dim();
  const double nngb = target.nngb, hmin = target.hmin, hcap = target.hcap;
  // the candidates bound the support: while 2h stays inside their radius, sums over
  // them are those over every neighbor, term by term. An iterate beyond it gathers
  // them again up to the largest support allowed; (1 - 1e-9): a few ulps of
  // rounding in r and r/h never let a dropped candidate count
  const double cap_support = Kernel::support * hcap;
  auto cover               = [&](double hh) {
    if (cand.radius < cap_support && Kernel::support * hh > (1.0 - 1.0e-9) * cand.radius)
      source.gather(cap_support, cand);
  };

  SmoothingSolution out;
  double hh = std::min(std::max(h_start, hmin), hcap);
  if (!(hh > 0.0)) hh = hcap;
  cover(hh);
  double lo = hmin, hi = hcap;
  bool hi_valid = false;
  // every evaluation is the full set of sums (one pass over the candidates gives
  // them all): the last one is the result, nothing is summed again. The first, at
  // the starting h, usually meets the tolerance already
  double f        = 0.0;
  double h_summed = -1.0;    // the h out.sums are at
  int it          = 0;
  for (; it < target.maxiter; it++) {
    out.sums        = particle_sums(kernel, hh, x_i, xt_i, cand, weights);
    h_summed        = hh;
    f               = out.sums.measure - nngb;
    const double dn = out.sums.dmeasure;
    if (std::fabs(f) <= target.tol * nngb || (f > 0.0 && hh <= hmin)) {    // hmin is a floor
      out.status = std::fabs(f) > target.tol * nngb ? SmoothingStatus::FLOOR
                                                    : SmoothingStatus::CONVERGED;
      break;
    }
    if (f < 0.0)
      lo = hh;
    else {
      hi       = hh;
      hi_valid = true;
    }
    const double hn = dn > 0.0 ? hh - f / dn : -1.0;
    if (f > 0.0 && hmin > 0.0 && hn <= hmin)    // try the floor itself
      hh = hmin;
    else if (dn > 0.0 && hn > lo && hn < hi)
      hh = hn;
    else if (hi_valid)
      hh = 0.5 * (lo + hi);
    else if (hh >= hcap) {
      out.status   = SmoothingStatus::CAP;
      out.h_needed = hcap * std::pow(nngb / (f + nngb), 1.0 / dim);
      break;
    } else
      hh = dn > 0.0 ? hcap : std::min(hcap, 2.0 * hh);
    cover(hh);
  }
  out.evaluations = std::min(it + 1, target.maxiter);
  // not converged within maxiter: the sums at the last iterate (not evaluated yet)
  if (hh != h_summed) out.sums = particle_sums(kernel, hh, x_i, xt_i, cand, weights);
  out.h        = hh;
  out.residual = f;
  // held at the cap or at the floor, h does not depend on the positions: the
  // constraint's dh_i/dr_k = 0, so A_i = 0 (f_ij = 1: the pair force stays
  // antisymmetric, momentum and energy are still conserved)
  if (out.status == SmoothingStatus::CAP || out.status == SmoothingStatus::FLOOR)
    out.sums.grad_h_factor = 0.0;
  return out;
}

}    // namespace SPHDI
