/* SPH-DI density unit (see sphdi_density.h). */
#include "sphdi_density.h"

#include "sphdi_formulation.h"

namespace SPHDI {

namespace {
  // N(h) and dN/dh over the candidates from the constraint sum alone (no y, no n):
  // the evaluations of the iteration after the first one
  template <KernelType T>
  double measure_only(double h, double xt_i, double count_norm, double w0, const Candidates &cand,
                      double &dmeasure)
  {
    const double hinv = 1.0 / h;
    const double *r = cand.r.data(), *xt = cand.xt.data();
    double sum = xt_i * w0, dsum = 0.0;
    for (int k = 0; k < cand.count; k++) {
      const double s = r[k] * hinv;
      if (s >= Kernel::support) continue;
      sum += xt[k] * Shape<T>::w(s);
      dsum -= xt[k] * Shape<T>::dw(s) * s;
    }
    dmeasure = count_norm * dsum * hinv / xt_i;
    return count_norm * sum / xt_i;
  }
}    // namespace

ParticleSums particle_sums(const Kernel &kernel, double h, double x_i, double xt_i,
                           const Candidates &cand, const SumWeights &weights)
{
  const int dim     = kernel.dim();
  const double hinv = 1.0 / h;
  const double w0   = kernel.w(0.0);
  // self terms (s = 0): dW/dh = -sigma h^-(D+1) D w(0)
  double sum_n = w0, sum_yt = xt_i * w0, sum_dyt = xt_i * dim * w0;
  double sum_y = x_i * w0, sum_dy = x_i * dim * w0;
  double nneigh    = 0.0;
  const int *cj    = cand.index.data();
  const double *cr = cand.r.data();
  const double *xw = weights.x, *xtw = weights.xt;
  with_kernel_type(kernel.type(), [&](auto kernel_type) {
    using S = Shape<decltype(kernel_type)::value>;
    for (int k = 0; k < cand.count; k++) {
      const double s = cr[k] * hinv;
      if (s >= Kernel::support) continue;
      const int j     = cj[k];
      const double wk = S::w(s);
      const double dk = dim * wk + s * S::dw(s);
      sum_n += wk;
      sum_yt += xtw[j] * wk;
      sum_dyt += xtw[j] * dk;
      sum_y += xw[j] * wk;
      sum_dy += xw[j] * dk;
      nneigh += 1.0;
    }
  });
  const double wnorm = kernel.sigma() * ipow(hinv, dim);
  const double dnorm = -kernel.sigma() * ipow(hinv, dim + 1);
  ParticleSums out;
  out.number_density = wnorm * sum_n;
  out.yt             = wnorm * sum_yt;
  out.y              = wnorm * sum_y;
  out.grad_h_factor  = Scheme::grad_h_factor(dim, h, dnorm * sum_dy, out.yt, dnorm * sum_dyt);
  out.neighbors      = nneigh;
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
  const double count_norm = unit_ball_volume(dim) * ipow(Kernel::support, dim) * kernel.sigma();
  const double w0         = kernel.w(0.0);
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
  // the first evaluation is the full set of sums at the starting h, which usually
  // meets the tolerance already: then nothing else is summed
  out.sums  = particle_sums(kernel, hh, x_i, xt_i, cand, weights);
  double dn = out.sums.dmeasure;
  double f  = out.sums.measure - nngb;
  int it    = 0;
  for (; it < target.maxiter; it++) {
    if (it > 0)
      f = with_kernel_type(kernel.type(),
                           [&](auto kernel_type) {
                             return measure_only<decltype(kernel_type)::value>(hh, xt_i, count_norm,
                                                                               w0, cand, dn);
                           }) -
          nngb;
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
  if (it > 0) out.sums = particle_sums(kernel, hh, x_i, xt_i, cand, weights);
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
