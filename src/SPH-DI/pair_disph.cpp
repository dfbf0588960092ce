/* SPH-DI pair style disph. See doc/pair_disph.rst for the equations.

   With the per-particle terms q_i = x_i P_i / y_i^2 and the grad-h factor A_i of
   fix disph/h, the pair (i, j) contributes (doc/theory.md, section 5)
     m_i dv_i/dt  = -[c_ij grad_i W_ij(h_i) + c_ji grad_i W_ij(h_j)]
     m_i du_i/dt  =  c_ij (v_i - v_j) . grad_i W_ij(h_i)
     c_ij = q_i (x_j - xt_j A_i)
   and the mirrored terms to j, so momentum and total energy are conserved to
   round-off for any choice of (x, xt). Velocities are atom->vest, the estimate of
   v at the time of the positions that fix sph provides.
   The artificial conduction (keyword conduction, sphdi_conduction.h) adds to
   m_i du_i/dt a rate whose negative goes to j: it moves thermal energy only.

   In a comoving run (fix disph/cosmo, template argument COSMO) positions and h are
   comoving, velocities peculiar and esph comoving: the viscosity sees the physical
   velocity difference (peculiar + Hubble flow H a x_ij) and the physical sound
   speed, and the pressure force, viscous force and viscous heating are scaled to
   the kick factor the fix applies to f and desph (doc/fix_disph_cosmo.rst). */

#include "pair_disph.h"

#include "atom.h"
#include "citeme.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "fix.h"
#include "fix_disph_h.h"
#include "fix_disph_kdk.h"
#include "force.h"
#include "group.h"
#include "memory.h"
#include "modify.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "sphdi_integrators.h"
#include "sphdi_threads.h"
#include "update.h"
#include "utils.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

using namespace LAMMPS_NS;
using SPHDI::Formulation;
using SPHDI::Kernel;
using SPHDI::KernelType;
using SPHDI::Scheme;

static const char cite_saitoh_makino_2013[] =
    "pair_style disph: doi:10.1088/0004-637X/768/1/44\n\n"
    "@Article{Saitoh2013,\n"
    " author = {T. R. Saitoh and J. Makino},\n"
    " title = {A Density-Independent Formulation of Smoothed Particle Hydrodynamics},\n"
    " journal = {The Astrophysical Journal},\n"
    " year = 2013,\n"
    " volume = 768,\n"
    " number = 1,\n"
    " pages = {44}\n"
    "}\n\n";

static const char cite_hopkins_2013[] =
    "pair_style disph: doi:10.1093/mnras/sts210\n\n"
    "@Article{Hopkins2013,\n"
    " author = {P. F. Hopkins},\n"
    " title = {A General Class of {L}agrangian Smoothed Particle Hydrodynamics Methods and\n"
    "  Implications for Fluid Mixing Problems},\n"
    " journal = {Monthly Notices of the Royal Astronomical Society},\n"
    " year = 2013,\n"
    " volume = 428,\n"
    " number = 4,\n"
    " pages = {2840--2856}\n"
    "}\n\n";

const SPHDI::ComovingFactors PairDISPH::static_factors{};

PairDISPH::PairDISPH(LAMMPS *lmp) :
    Pair(lmp), scheme_{Formulation::DISPH}, kernel_type(KernelType::CUBIC), gradient_tc92(1),
    energy_fixed(0), exponent_contrast(0.0), exponent_resolved(false), gamma(nullptr),
    cut_global(0.0), fix_h(nullptr), integrator(nullptr), comoving_(nullptr), nmax(0), qw(nullptr),
    rhow(nullptr), hinvw(nullptr), gnormw(nullptr), massw(nullptr), alphaw(nullptr),
    balsaraw(nullptr)
{
  if (!atom->esph_flag || !atom->rho_flag || !atom->vest_flag)
    error->all(FLERR,
               "Pair style disph requires atom attributes esph, rho and vest (atom_style sph)");
  if (lmp->citeme) {
    lmp->citeme->add(cite_saitoh_makino_2013);
    lmp->citeme->add(cite_hopkins_2013);
  }
  restartinfo   = 1;
  single_enable = 0;
  one_coeff     = 0;
  // pairs with ghosts are evaluated on both sides and ghosts get no force, so the
  // virial is tallied pair by pair, not from f.r
  no_virial_fdotr_compute = 1;
}

PairDISPH::~PairDISPH()
{
  if (allocated) {
    memory->destroy(setflag);
    memory->destroy(cutsq);
    memory->destroy(gamma);
  }
  memory->destroy(qw);
  memory->destroy(rhow);
  memory->destroy(hinvw);
  memory->destroy(gnormw);
  memory->destroy(massw);
  memory->destroy(alphaw);
  memory->destroy(balsaraw);
}

/* forces active: the active owned atoms, and the atoms the pair loop reads the
   per-particle terms of (the active ones and the entries of their rows; the rows of
   the others may not exist in the support list, and their terms are not needed) */
void PairDISPH::flag_active(int nall)
{
  const int nlocal = atom->nlocal;
  active_flags.resize(nlocal);
  for (int i = 0; i < nlocal; i++) active_flags[i] = integrator->is_active(i);
  term_flags.assign(nall, 0);
  const SPHDI::SupportNeighborList &neigh = fix_h->support_neighbors();
  char *flag                              = term_flags.data();
  for (int i = 0; i < nlocal; i++) {
    if (!active_flags[i]) continue;
    flag[i]          = 1;
    const int *jlist = neigh.neighbors(i);
    const int jnum   = neigh.count(i);
    for (int jj = 0; jj < jnum; jj++) flag[jlist[jj]] = 1;
  }
}

/* per-particle terms for owned and ghost atoms: divisions and powers once per
   particle instead of per pair (forces active: of the flagged atoms only) */
void PairDISPH::particle_terms(int nall)
{
  if (nall > nmax) {
    nmax = atom->nmax;
    memory->destroy(qw);
    memory->destroy(rhow);
    memory->destroy(hinvw);
    memory->destroy(gnormw);
    memory->destroy(massw);
    memory->destroy(alphaw);
    memory->destroy(balsaraw);
    memory->create(hinvw, nmax, "pair:disph:hinv");
    memory->create(massw, nmax, "pair:disph:mass");
    memory->create(alphaw, nmax, "pair:disph:alpha");
    memory->create(balsaraw, nmax, "pair:disph:balsara");
    memory->create(gnormw, nmax, "pair:disph:gnorm");
    memory->create(qw, nmax, "pair:disph:q");
    memory->create(rhow, nmax, "pair:disph:rho");
  }
  const double *esph = atom->esph;
  const int *type    = atom->type;
  const double *y    = fix_h->y;
  const double *h    = fix_h->h;
  // instantiated twice: for an all-gas run the test is compiled out
  const FixDISPHH::GasTest gas_of = fix_h->gas_test();
  const bool conduct              = conduction_.active();
  const bool evolving             = viscosity_.evolution != SPHDI::AlphaEvolution::NONE;
  if (conduct && static_cast<int>(cond_u.size()) < nall) {
    cond_u.assign(nmax > nall ? nmax : nall, 0.0);
    cond_p.assign(cond_u.size(), 0.0);
  }
  const int nthreads = comm->nthreads;
  const char *needed = integrator ? term_flags.data() : nullptr;
  auto loop          = [&](auto gas) {
    const int dim = domain->dimension;
#if defined(_OPENMP)
#  pragma omp parallel for schedule(static) num_threads(nthreads) if (nthreads > 1)
#endif
    for (int i = 0; i < nall; i++) {
      if (needed && !needed[i]) continue;
      if (!gas(i)) {    // in no pair: no terms
        hinvw[i] = gnormw[i] = qw[i] = rhow[i] = massw[i] = alphaw[i] = 0.0;
        balsaraw[i]                                                   = 1.0;
        if (conduct) cond_u[i] = cond_p[i] = 0.0;
        continue;
      }
      const double m = mass_of(i);
      const double g = gamma[type[i]];
      const double x = fix_h->x_weight[i];
      massw[i]       = m;
      // the viscosity coefficient and switch of the pairs: alpha_ij = (alpha_i +
      // alpha_j)/2 (B_i + B_j)/2 (Viscosity::pair_alpha, to the bit) with the
      // constant alpha or B = 1 where they do not vary
      alphaw[i]      = evolving ? fix_h->alpha[i] : viscosity_.alpha;
      balsaraw[i]    = viscosity_.balsara ? fix_h->balsara[i] : 1.0;
      const double p = scheme_.pressure(y[i], m, esph[i], g);
      hinvw[i]       = 1.0 / h[i];
      gnormw[i]      = kernel_->sigma() * SPHDI::ipow(hinvw[i], dim + 1);
      qw[i]          = (x / y[i]) * (p / y[i]);    // x P / y^2 without under/overflow of y^2
      rhow[i]        = scheme_.mass_density(y[i], m, esph[i], g);
      if (conduct) {
        cond_u[i] = esph[i] / m;
        cond_p[i] = p;
      }
    }
  };
  if (!gas_of.mask)
    return loop([](int) {
      return true;
    });
  return loop(gas_of);
}

/* the pairs of owned atoms [ibegin, iend): each owned pair once (j > i), each
   owned-ghost pair on both owners' sides; forces and energy rates go to owned atoms
   only, into fout (3 per atom) and deout (atom->f and desph, or a thread's buffer).
   EVFLAG (energy/virial tally this step) is a template argument, so the loop of the
   other steps holds no tally.
   Per owned atom i three passes: the list entries that are pairs of i are packed
   (their j and separation; every entry written, the end advanced only for a pair,
   so no branch to mispredict), the pair terms computed over the packed pairs in a
   loop without branches (kernel shapes with their pieces selected, the viscosity
   zero where the pair recedes) that vectorises, i's sums reduced in lanes, and the
   terms of each j added to it in list order. */
template <SPHDI::KernelType T, bool TC92, bool EVFLAG, bool COSMO>
void PairDISPH::pair_loop(int ibegin, int iend, double *fout, double *deout, PairShare &share)
{
  const double *x0      = atom->x[0];    // atom->x and vest are contiguous blocks
  const double *v0      = atom->vest[0];
  const int nlocal      = atom->nlocal;
  const double *xw      = fix_h->x_weight;
  const double *xtw     = fix_h->xt_weight;
  const double *h       = fix_h->h;
  const double *gradh   = fix_h->grad_h_factor;
  const double *bswitch = balsaraw;    // the pair coefficient's per-particle factors
  const double *alpha   = alphaw;
  const double *cs      = fix_h->sound_speed;
  const double *hinv = hinvw, *gnorm = gnormw, *q = qw, *rho = rhow, *mass = massw;
  const double *cu = cond_u.data(), *cp = cond_p.data();
  // local copies: their members stay in registers through the pair loop (read
  // through `this` they would be loads inside a branch, which does not vectorise)
  const SPHDI::Viscosity viscosity   = viscosity_;
  const SPHDI::Conduction conduction = conduction_;
  const SPHDI::Units units           = units_;
  const bool visc                    = viscosity.active();
  const double visc_factor           = visc ? 1.0 : 0.0;
  const bool conduct                 = conduction.active();
  // Pi_ij from speeds as a specific energy, and the energy rates (force x velocity)
  // as the desph fix sph integrates (sphdi_units.h)
  const double pi_scale                   = units.specific_energy(1.0);
  const double rate_scale                 = units.esph_rate_for_fix_sph(1.0);
  const SPHDI::SupportNeighborList &neigh = fix_h->support_neighbors();
  const SPHDI::ComovingFactors cf         = comoving();
  const double cond_scale                 = conduction.comoving_signal_scale(cf);
  bigint interacting                      = 0;
  double virial_sum[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};    // (in registers, not in share)
  // fix disph/kdk forces active: a pair with an active particle gives the force and
  // energy rate to its active members only (the owner of a ghost computes its own);
  // the flags of the owned atoms are read once per evaluation (pair_loops)
  const char *only = integrator ? active_flags.data() : nullptr;
  // the packed pairs of one i: j, the separation, and the pair's force and the
  // energy rate of j
  int most = 0;
  // (the list holds each atom's entries j > i first, then its owned j < i: with
  // forces active an active row also reads the latter, for its inactive partners)
  const auto row_length = [&](int i) {
    return only ? neigh.count(i) : neigh.forward_count(i);
  };
  // (an inactive row is not read: the list may not have searched it)
  for (int i = ibegin; i < iend; i++)
    if (!only || only[i]) most = std::max(most, row_length(i));
  std::vector<int> pj(most);
  std::vector<double> pair_data(8 * static_cast<size_t>(most));
  double *pdx = pair_data.data(), *pdy = pdx + most, *pdz = pdy + most, *prsq = pdz + most;
  double *pf = prsq + most, *pde = pf + most, *pw = pde + most, *pg = pw + most;

  for (int i = ibegin; i < iend; i++) {
    // an inactive row is skipped: its pairs with active atoms are taken from their rows
    if (only && !only[i]) continue;
    const double xi = x0[3 * i], yi = x0[3 * i + 1], zi = x0[3 * i + 2];
    const double supp_i = Kernel::support * h[i];
    const double hinv_i = hinv[i], gnorm_i = gnorm[i];
    const double qi = q[i], Ai = gradh[i], xwi = xw[i], xti = xtw[i];
    const double mi = mass[i], rhoi = rho[i], csi = cs[i], alphai = alpha[i], bi = bswitch[i];
    const double cui = conduct ? cu[i] : 0.0, cpi = conduct ? cp[i] : 0.0;
    const double vxi = v0[3 * i], vyi = v0[3 * i + 1], vzi = v0[3 * i + 2];
    const int *jlist = neigh.neighbors(i);
    const int jnum   = row_length(i);

    // the pairs of i (an active atom): j > i, or (forces active) an owned j < i that is
    // inactive (an owned pair with an active j < i is seen from j), r < max(2h_i, 2h_j)
    int npair = 0;
    for (int jj = 0; jj < jnum; jj++) {
      const int j = jlist[jj];
      // (& rather than &&: owned or ghost is no branch; the test of `only` is the same
      // for every pair)
      const bool active_j = (j < nlocal) & (!only || only[j]);
      const double delx   = xi - x0[3 * j];
      const double dely   = yi - x0[3 * j + 1];
      const double delz   = zi - x0[3 * j + 2];
      const double rsq    = delx * delx + dely * dely + delz * delz;
      const double supp_j = Kernel::support * h[j];
      const double supp   = supp_i > supp_j ? supp_i : supp_j;
      pj[npair]           = j;
      pdx[npair]          = delx;
      pdy[npair]          = dely;
      pdz[npair]          = delz;
      prsq[npair]         = rsq;
      npair += ((j >= i) | !active_j) & (rsq < supp * supp) & (rsq > 0.0);
    }

    double fxi = 0.0, fyi = 0.0, fzi = 0.0, dei = 0.0;
#pragma omp simd reduction(+ : fxi, fyi, fzi, dei)
    for (int k = 0; k < npair; k++) {
      const int j       = pj[k];
      const double delx = pdx[k], dely = pdy[k], delz = pdz[k], rsq = prsq[k];
      const double r      = std::sqrt(rsq);
      const double rinv   = 1.0 / r;
      const double supp_j = Kernel::support * h[j];
      // the masks as factors (a choice would move the loads of j into a branch)
      const double in_i = r < supp_i ? 1.0 : 0.0, in_j = r < supp_j ? 1.0 : 0.0;
      const double gi  = in_i * (gnorm_i * SPHDI::gradient_shape_select<T, TC92>(r * hinv_i));
      const double gj  = in_j * (gnorm[j] * SPHDI::gradient_shape_select<T, TC92>(r * hinv[j]));
      const double cij = qi * (xw[j] - xtw[j] * Ai);
      const double cji = q[j] * (xwi - xti * gradh[j]);

      const double dvx  = vxi - v0[3 * j];
      const double dvy  = vyi - v0[3 * j + 1];
      const double dvz  = vzi - v0[3 * j + 2];
      const double dvdr = dvx * delx + dvy * dely + dvz * delz;

      double fpair    = -(cij * gi + cji * gj) * rinv;
      double dei_pair = cij * gi * rinv * dvdr;
      double dej_pair = cji * gj * rinv * dvdr;
      if constexpr (COSMO) fpair *= cf.pressure_force;
      // the viscosity acts on the physical velocity difference, Hubble flow included
      double dvdr_visc = dvdr;
      if constexpr (COSMO) dvdr_visc += cf.hubble_flow * rsq;

      {    // Pi_ij = 0 where the pair recedes (dvdr_visc >= 0), and without viscosity
        const double alpha_ij = 0.5 * (alphai + alpha[j]) * 0.5 * (bi + bswitch[j]);
        double ci = csi, cj = cs[j];
        if constexpr (COSMO) {
          ci *= cf.sound_scale;
          cj *= cf.sound_scale;
        }
        const double pi_ij =
            pi_scale * viscosity.pi_ij(ci, cj, dvdr_visc * rinv, rhoi, rho[j], alpha_ij);
        const double gbar = 0.5 * (gi + gj);
        const double mmpg = visc_factor * (mi * mass[j] * pi_ij * gbar * rinv);
        double heat       = 0.5 * mmpg * dvdr_visc;
        if constexpr (COSMO) {
          fpair -= mmpg * cf.viscous_force;
          heat *= cf.viscous_heat;
        } else {
          fpair -= mmpg;
        }
        dei_pair += heat;
        dej_pair += heat;
      }
      pw[k] = dvdr_visc * rinv;    // what the conduction pass needs
      pg[k] = -0.5 * (gi + gj);
      fxi += delx * fpair;
      fyi += dely * fpair;
      fzi += delz * fpair;
      dei += dei_pair;
      pf[k]  = fpair;
      pde[k] = dej_pair;
    }
    if (conduct) {    // (its arrays exist only when it is on: a pass of its own)
      for (int k = 0; k < npair; k++) {
        const int j = pj[k];
        // comoving: the physical signal speed (of the comoving P and rho, and the
        // physical approach speed); the rest of the rate is the fix's 1/a kick
        double vsig_u = conduction.signal_speed(cpi, cp[j], rhoi, rho[j], pw[k], units);
        if constexpr (COSMO) vsig_u *= cond_scale;
        const double rate =
            conduction.pair_rate(mi, mass[j], cui, cu[j], rhoi, rho[j], vsig_u, pg[k]);
        dei += rate;
        pde[k] -= rate;
      }
    }

    for (int k = 0; k < npair; k++) {
      const int j        = pj[k];
      const double fpair = pf[k];
      const double delx = pdx[k], dely = pdy[k], delz = pdz[k];
      const bool active_j = j < nlocal && (!only || only[j]);
      interacting += j < nlocal ? 2 : 1;
      if (active_j) {
        fout[3 * j] -= delx * fpair;
        fout[3 * j + 1] -= dely * fpair;
        fout[3 * j + 2] -= delz * fpair;
        deout[j] += rate_scale * pde[k];
      }
      if constexpr (EVFLAG) {
        // the virial of the pair, half to each owned member (the pair of an owned
        // and a ghost atom is evaluated on both owners' sides)
        const double half = j < nlocal ? 1.0 : 0.5;
        const double v[6] = {delx * delx, dely * dely, delz * delz,
                             delx * dely, delx * delz, dely * delz};
        for (int m = 0; m < 6; m++) virial_sum[m] += half * fpair * v[m];
        if (vflag_atom) {    // (a single thread: vatom[j] is shared)
          for (int m = 0; m < 6; m++) vatom[i][m] += 0.5 * fpair * v[m];
          if (j < nlocal)
            for (int m = 0; m < 6; m++) vatom[j][m] += 0.5 * fpair * v[m];
        }
      }
    }
    if (!std::isfinite(fxi + fyi + fzi + dei) && share.bad_atom < 0) share.bad_atom = i;
    fout[3 * i] += fxi;
    fout[3 * i + 1] += fyi;
    fout[3 * i + 2] += fzi;
    deout[i] += rate_scale * dei;
  }
  share.interacting = interacting;
  for (int m = 0; m < 6; m++) share.virial[m] += virial_sum[m];
}

/* the threads of the pair loop: comm->nthreads (package omp N), one where the
   per-atom virial is tallied (it is written for both members of a pair) */
int PairDISPH::pair_threads() const
{
  if (!SPHDI::threads_available() || vflag_atom) return 1;
  return std::max(1, std::min(comm->nthreads, atom->nlocal));
}

/* the pair loop over all owned atoms: thread t takes the t-th contiguous chunk of
   them and adds to its buffer (thread 0 to f and desph directly); the buffers are
   then summed into f and desph in thread order. Returns the number of interacting
   pairs counted for both members. */
template <SPHDI::KernelType T, bool TC92, bool EVFLAG, bool COSMO> bigint PairDISPH::pair_loops()
{
  const int nlocal   = atom->nlocal;
  const int nthreads = pair_threads();
  std::vector<PairShare> shares(nthreads);
  if (static_cast<int>(thread_rates.size()) != nthreads - 1) thread_rates.resize(nthreads - 1);
  for (auto &buf : thread_rates)
    if (static_cast<int>(buf.size()) < 4 * nlocal) buf.resize(4 * static_cast<size_t>(atom->nmax));
  double *f     = nlocal > 0 ? atom->f[0] : nullptr;
  double *desph = atom->desph;

#if defined(_OPENMP)
#  pragma omp parallel num_threads(nthreads) if (nthreads > 1)
#endif
  {
    // chunk c to thread c (or c mod the threads there are, if fewer were given)
    for (int c = SPHDI::thread_index(); c < nthreads; c += SPHDI::threads_running()) {
      int ibegin, iend;
      SPHDI::chunk_range(nlocal, nthreads, c, ibegin, iend);
      double *fout = f, *deout = desph;
      if (c > 0) {
        fout  = thread_rates[c - 1].data();
        deout = fout + 3 * static_cast<size_t>(nlocal);
        std::fill(fout, fout + 4 * static_cast<size_t>(nlocal), 0.0);
      }
      pair_loop<T, TC92, EVFLAG, COSMO>(ibegin, iend, fout, deout, shares[c]);
    }
    if (nthreads > 1) {
#if defined(_OPENMP)
#  pragma omp barrier
#  pragma omp for schedule(static)
#endif
      for (int i = 0; i < nlocal; i++)
        for (int k = 1; k < nthreads; k++) {
          const double *buf = thread_rates[k - 1].data();
          f[3 * i] += buf[3 * i];
          f[3 * i + 1] += buf[3 * i + 1];
          f[3 * i + 2] += buf[3 * i + 2];
          desph[i] += buf[3 * static_cast<size_t>(nlocal) + i];
        }
    }
  }

  bigint interacting = 0;
  int bad            = -1;
  for (const PairShare &share : shares) {
    interacting += share.interacting;
    if (EVFLAG && vflag_global)
      for (int k = 0; k < 6; k++) virial[k] += share.virial[k];
    if (bad < 0) bad = share.bad_atom;
  }
  if (bad >= 0)
    error->one(FLERR, "Pair style disph: atom {} got a non-finite force or energy rate at step {}",
               atom->tag[bad], update->ntimestep);
  return interacting;
}

void PairDISPH::compute(int eflag, int vflag)
{
  ev_init(eflag, vflag);
  const int nlocal = atom->nlocal;
  if (integrator) flag_active(nlocal + atom->nghost);
  particle_terms(nlocal + atom->nghost);

  // the pair loop is instantiated per kernel and gradient, so the kernel shape
  // is inlined in the innermost loop
  const bool cosmo   = comoving_ && comoving_->active;
  bigint interacting = SPHDI::with_kernel_type(kernel_->type(), [&](auto kernel_type) {
    constexpr SPHDI::KernelType T = decltype(kernel_type)::value;
    if (cosmo) {
      if (evflag)
        return kernel_->tc92() ? pair_loops<T, true, true, true>()
                               : pair_loops<T, false, true, true>();
      return kernel_->tc92() ? pair_loops<T, true, false, true>()
                             : pair_loops<T, false, false, true>();
    }
    if (evflag)
      return kernel_->tc92() ? pair_loops<T, true, true, false>()
                             : pair_loops<T, false, true, false>();
    return kernel_->tc92() ? pair_loops<T, true, false, false>()
                           : pair_loops<T, false, false, false>();
  });
  fix_h->count_interacting(interacting);

  double *esph  = atom->esph;
  double *desph = atom->desph;
  // energy fixed: this style's energy rates are not applied, esph stays as it is
  if (energy_fixed)
    for (int i = 0; i < nlocal; i++) desph[i] = 0.0;
  // The "potential" energy of a gas is its thermal energy, so etotal = KE + sum m u.
  // During a step fix sph has advanced esph by half a step when forces are computed
  // and completes it with dt/2 * desph afterwards: report that end-of-step value,
  // which is the one the kinetic energy of the same thermo line belongs to.
  // (A setup that continues an earlier run computes with that run's half-step esph.)
  if (eflag_either) {
    // (fix disph/kdk and disph/cosmo predict esph to the end of the step instead, and
    // add the correction of their second kick to this tally)
    const double half_dt = update->setupflag || energy_predicted ? 0.0
                                                                 : 0.5 * update->dt * force->ftm2v;
    const bool continues = fix_h->setup_continues();
    for (int i = 0; i < nlocal; i++) {
      const double e = continues ? fix_h->end_of_step_esph(i) : esph[i] + half_dt * desph[i];
      if (eflag_global) eng_vdwl += e;
      if (eflag_atom) eatom[i] += e;
    }
  }
}

void PairDISPH::allocate()
{
  allocated   = 1;
  const int n = atom->ntypes + 1;
  memory->create(setflag, n, n, "pair:setflag");
  memory->create(cutsq, n, n, "pair:cutsq");
  memory->create(gamma, n, "pair:gamma");
  for (int i = 0; i < n; i++) {
    gamma[i] = 0.0;
    for (int j = 0; j < n; j++) setflag[i][j] = 0;
  }
}

/* pair_style disph disph|ssph [kernel K] [gradient tc92|exact] [viscosity A B]
   [switch balsara|none|mm97 ...|cd10 ...] [exponent K|auto C] [energy integrate|fixed]
   [conduction ALPHA_U price|velocity] */
namespace {
bool is_settings_keyword(const std::string &word)
{
  return word == "kernel" || word == "gradient" || word == "viscosity" || word == "exponent" ||
         word == "switch" || word == "energy" || word == "conduction";
}
}    // namespace

void PairDISPH::settings(int narg, char **arg)
{
  // the formulation word is optional (default disph): inside pair_style hybrid the
  // word "disph" would start a new sub-style, so there DISPH is written without it
  int iarg            = 0;
  scheme_.formulation = Formulation::DISPH;
  if (narg >= 1 && !is_settings_keyword(arg[0])) {
    try {
      scheme_.formulation = Scheme::parse(arg[0]);
    } catch (std::invalid_argument &) {
      error->all(FLERR, "Pair style disph: unknown formulation '{}' (expected disph or ssph)",
                 arg[0]);
    }
    iarg = 1;
  }
  kernel_type        = KernelType::CUBIC;
  int gradient_given = 0;
  gradient_tc92      = 1;
  viscosity_         = SPHDI::Viscosity();
  viscosity_.balsara = false;
  scheme_.exponent   = 1.0;
  exponent_contrast  = 0.0;
  exponent_resolved  = false;
  energy_fixed       = 0;
  conduction_        = SPHDI::Conduction();

  auto need = [&](int n, const char *kw) {
    if (iarg + n >= narg)
      error->all(FLERR, "Pair style disph: keyword '{}' needs {} value(s)", kw, n);
  };
  while (iarg < narg) {
    const std::string kw = arg[iarg];
    if (kw == "kernel") {
      need(1, "kernel");
      try {
        kernel_type = Kernel::parse(arg[iarg + 1]);
      } catch (std::invalid_argument &) {
        error->all(FLERR,
                   "Pair style disph: unknown kernel '{}' (expected cubic, wendland2 or "
                   "wendland4)",
                   arg[iarg + 1]);
      }
      iarg += 2;
    } else if (kw == "gradient") {
      need(1, "gradient");
      const std::string g = arg[iarg + 1];
      if (g == "tc92")
        gradient_tc92 = 1;
      else if (g == "exact")
        gradient_tc92 = 0;
      else
        error->all(FLERR, "Pair style disph: unknown gradient '{}' (expected tc92 or exact)", g);
      gradient_given = 1;
      iarg += 2;
    } else if (kw == "viscosity") {
      need(2, "viscosity");
      viscosity_.alpha = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      viscosity_.beta  = utils::numeric(FLERR, arg[iarg + 2], false, lmp);
      if (viscosity_.alpha < 0.0 || viscosity_.beta < 0.0)
        error->all(FLERR, "Pair style disph: viscosity ALPHA BETA must be >= 0, got {} {}",
                   arg[iarg + 1], arg[iarg + 2]);
      iarg += 3;
    } else if (kw == "exponent") {
      need(1, "exponent");
      if (scheme_.formulation != Formulation::DISPH)
        error->all(FLERR, "Pair style disph: keyword exponent applies to formulation disph only");
      if (strcmp(arg[iarg + 1], "auto") == 0) {
        need(2, "exponent auto");
        exponent_contrast = utils::numeric(FLERR, arg[iarg + 2], false, lmp);
        if (!(exponent_contrast > 1.0))
          error->all(FLERR, "Pair style disph: exponent auto CONTRAST must be > 1, got {}",
                     arg[iarg + 2]);
        scheme_.exponent = 1.0;    // until the first run chooses it
        iarg += 3;
        continue;
      }
      scheme_.exponent  = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      exponent_contrast = 0.0;
      if (!(scheme_.exponent > 0.0 && scheme_.exponent <= 1.0))
        error->all(FLERR, "Pair style disph: exponent must be in (0,1], got {}", arg[iarg + 1]);
      iarg += 2;
    } else if (kw == "switch") {
      need(1, "switch");
      iarg = parse_switch(narg, arg, iarg + 1);
    } else if (kw == "energy") {
      need(1, "energy");
      const std::string e = arg[iarg + 1];
      if (e == "integrate")
        energy_fixed = 0;
      else if (e == "fixed")
        energy_fixed = 1;
      else
        error->all(FLERR, "Pair style disph: unknown energy '{}' (expected integrate or fixed)", e);
      iarg += 2;
    } else if (kw == "conduction") {
      need(2, "conduction");
      conduction_.alpha = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      if (!(conduction_.alpha >= 0.0))
        error->all(FLERR, "Pair style disph: conduction ALPHA_U must be >= 0, got {}",
                   arg[iarg + 1]);
      try {
        conduction_.signal = SPHDI::Conduction::parse(arg[iarg + 2]);
      } catch (std::invalid_argument &) {
        error->all(FLERR,
                   "Pair style disph: unknown conduction signal '{}' (expected price or velocity)",
                   arg[iarg + 2]);
      }
      iarg += 3;
    } else {
      error->all(FLERR, "Pair style disph: unknown keyword '{}'", kw);
    }
  }
  if (kernel_type != KernelType::CUBIC) {
    if (gradient_given && gradient_tc92)
      error->all(FLERR, "Pair style disph: gradient tc92 is defined for kernel cubic only, not {}",
                 Kernel::name(kernel_type));
    gradient_tc92 = 0;
  }
}

/* switch balsara | none | mm97 [alpha_min A] [alpha_max A] [decay C] [start A] [balsara
   yes|no] | cd10 [alpha_min A] [alpha_max A] [decay L] [start A], from arg[iarg]; returns
   the index after the last word read */
int PairDISPH::parse_switch(int narg, char **arg, int iarg)
{
  using SPHDI::AlphaEvolution;
  const std::string s = arg[iarg++];
  viscosity_.set_evolution(AlphaEvolution::NONE);
  viscosity_.balsara = false;
  if (s == "balsara")
    viscosity_.balsara = true;
  else if (s == "mm97")
    viscosity_.set_evolution(AlphaEvolution::MM97);
  else if (s == "cd10")
    viscosity_.set_evolution(AlphaEvolution::CD10);
  else if (s != "none")
    error->all(FLERR,
               "Pair style disph: unknown switch '{}' (expected balsara, none, mm97 or cd10)", s);
  if (viscosity_.evolution == AlphaEvolution::NONE) return iarg;
  while (iarg < narg) {
    const std::string kw = arg[iarg];
    if (kw != "alpha_min" && kw != "alpha_max" && kw != "decay" && kw != "start" && kw != "balsara")
      break;
    if (iarg + 1 >= narg)
      error->all(FLERR, "Pair style disph: switch {} keyword '{}' needs a value", s, kw);
    const char *val = arg[iarg + 1];
    if (kw == "balsara") {
      if (viscosity_.evolution != AlphaEvolution::MM97)
        error->all(FLERR, "Pair style disph: switch {} has no keyword 'balsara' (mm97 only)", s);
      viscosity_.balsara = utils::logical(FLERR, val, false, lmp) == 1;
    } else {
      const double value = utils::numeric(FLERR, val, false, lmp);
      if (kw == "alpha_min") {
        if (!(value >= 0.0))
          error->all(FLERR, "Pair style disph: switch {} alpha_min must be >= 0, got {}", s, val);
        viscosity_.alpha_min = value;
      } else if (kw == "alpha_max") {
        if (!(value > 0.0))
          error->all(FLERR, "Pair style disph: switch {} alpha_max must be > 0, got {}", s, val);
        viscosity_.alpha_max = value;
      } else if (kw == "start") {
        if (!(value >= 0.0))
          error->all(FLERR, "Pair style disph: switch {} start must be >= 0, got {}", s, val);
        viscosity_.alpha_start = value;
      } else {
        if (!(value > 0.0))
          error->all(FLERR, "Pair style disph: switch {} decay must be > 0, got {}", s, val);
        viscosity_.decay = value;
      }
    }
    iarg += 2;
  }
  if (viscosity_.alpha_min > viscosity_.alpha_max)
    error->all(FLERR, "Pair style disph: switch {} alpha_min {} is larger than alpha_max {}", s,
               viscosity_.alpha_min, viscosity_.alpha_max);
  if (viscosity_.alpha_start >= 0.0 && (viscosity_.alpha_start < viscosity_.alpha_min ||
                                        viscosity_.alpha_start > viscosity_.alpha_max))
    error->all(FLERR,
               "Pair style disph: switch {} start {} is outside [alpha_min, alpha_max] = [{}, {}]",
               s, viscosity_.alpha_start, viscosity_.alpha_min, viscosity_.alpha_max);
  return iarg;
}

void PairDISPH::set_gamma(int ilo, int ihi, double value)
{
  for (int i = ilo; i <= ihi; i++) gamma[i] = value;
}

/* a potentials/ file: lines "gamma VALUE", '#' starts a comment */
double PairDISPH::read_gamma_file(const char *file)
{
  double value = 0.0;
  if (comm->me == 0) {
    FILE *fp = utils::open_potential(file, lmp, nullptr);
    if (!fp) error->one(FLERR, "Pair style disph: cannot open equation-of-state file {}", file);
    char line[1024];
    while (fgets(line, sizeof(line), fp)) {
      auto words = utils::split_words(utils::trim_comment(line));
      if (words.size() == 2 && words[0] == "gamma")
        value = utils::numeric(FLERR, words[1], false, lmp);
      else if (!words.empty())
        error->one(FLERR, "Pair style disph: unknown line '{}' in {}", utils::trim(line), file);
    }
    fclose(fp);
    if (value == 0.0) error->one(FLERR, "Pair style disph: no 'gamma' line in {}", file);
  }
  MPI_Bcast(&value, 1, MPI_DOUBLE, 0, world);
  return value;
}

/* pair_coeff I J GAMMA | FILE: gamma is a property of a particle type, so I and J
   must name the same types */
void PairDISPH::coeff(int narg, char **arg)
{
  if (narg != 3)
    error->all(FLERR, "Pair coeff for disph: expected 'pair_coeff I J GAMMA|FILE', got {} args",
               narg);
  if (!allocated) allocate();
  if (!arg[0][0] || !arg[1][0])
    error->all(FLERR, "Pair coeff for disph: empty atom type range '{}' '{}'", arg[0], arg[1]);
  int ilo, ihi, jlo, jhi;
  utils::bounds(FLERR, arg[0], 1, atom->ntypes, ilo, ihi, error);
  utils::bounds(FLERR, arg[1], 1, atom->ntypes, jlo, jhi, error);
  if (ilo != jlo || ihi != jhi)
    error->all(FLERR,
               "Pair coeff for disph: gamma is per type, I and J must be the same types "
               "(e.g. * * or 2 2), got {} {}",
               arg[0], arg[1]);

  double g;
  if (utils::is_double(arg[2]))
    g = utils::numeric(FLERR, arg[2], false, lmp);
  else
    g = read_gamma_file(arg[2]);
  if (!(g > 1.0)) error->all(FLERR, "Pair coeff for disph: gamma must be > 1, got {}", arg[2]);
  set_gamma(ilo, ihi, g);
  for (int i = ilo; i <= ihi; i++)
    for (int j = ilo; j <= ihi; j++) setflag[i][j] = 1;
}

void PairDISPH::init_style()
{
  auto fixes = modify->get_fix_by_style("^disph/h$");
  if (fixes.size() != 1)
    error->all(FLERR,
               "Pair style disph requires exactly one fix disph/h (it provides the smoothing "
               "lengths), found {}",
               fixes.size());
  fix_h  = dynamic_cast<FixDISPHH *>(fixes[0]);
  units_ = SPHDI::Units{force->mvv2e, force->ftm2v};
  if (!units_.consistent())
    error->all(FLERR,
               "Pair style disph: units {} has mvv2e = {} and ftm2v = {}, whose product is not 1: "
               "kinetic energy and accelerations would not match the thermal energy",
               update->unit_style, force->mvv2e, force->ftm2v);
  if (update->whichflag == 1) check_time_integration();
  integrator = nullptr;
  for (Fix *f : modify->get_fix_by_style("^disph/kdk$")) {
    auto *kdk = dynamic_cast<FixDISPHKDK *>(f);
    if (kdk && kdk->active_only()) integrator = kdk;
  }
  energy_predicted = !modify->get_fix_by_style("^disph/kdk$").empty() ||
                     !modify->get_fix_by_style("^disph/cosmo$").empty();
  // a comoving run: the fix's factors (it fills them in its own init, after this)
  comoving_ = nullptr;
  for (auto *fix : modify->get_fix_by_style("^disph/cosmo$")) {
    int dim   = -1;
    comoving_ = static_cast<const SPHDI::ComovingFactors *>(fix->extract("comoving_factors", dim));
  }
  if (exponent_contrast > 0.0 && !exponent_resolved) resolve_exponent();
  kernel_ = std::make_unique<Kernel>(kernel_type, domain->dimension, gradient_tc92 != 0);
  // the neighbor pairs come from fix disph/h (supports vary per particle); the
  // cutoff returned by init_one only sets the ghost-atom range
  fix_h->start_run_limit();
  cut_global = fix_h->neighbor_cutoff();
}

/* exponent auto C: at the first run, k = min(1, ln C / ln R) with R the ratio of the
   largest to the smallest (gamma-1) m u of the gas, so that the volume weights
   x = ((gamma-1) m u)^k span at most the factor C; kept for the later runs (a
   scheme that changed between runs would change the volume elements of the same
   particles) and written to restart files as the number. */
void PairDISPH::resolve_exponent()
{
  double lo = INFINITY, hi = 0.0;
  const int *type = atom->type;
  for (int i = 0; i < atom->nlocal; i++) {
    if (!is_gas_type(type[i])) continue;
    const double e = (gamma[type[i]] - 1.0) * atom->esph[i];
    lo             = e < lo ? e : lo;
    hi             = e > hi ? e : hi;
  }
  double range[2] = {-lo, hi};
  MPI_Allreduce(MPI_IN_PLACE, range, 2, MPI_DOUBLE, MPI_MAX, world);
  lo = -range[0];
  hi = range[1];
  // no gas yet, or an energy <= 0 (fix disph/h stops the run on it): decide later
  if (!(lo > 0.0) || !std::isfinite(hi)) return;
  scheme_.exponent  = SPHDI::Scheme::exponent_for_contrast(hi / lo, exponent_contrast);
  exponent_resolved = true;
  if (comm->me == 0)
    utils::logmesg(lmp,
                   "Pair style disph: exponent auto {}: (gamma-1) m u of the gas spans a factor "
                   "{:.4g}, energy exponent k = {:.6g}\n",
                   exponent_contrast, hi / lo, scheme_.exponent);
}

/* At the start of a run: every gas atom (of fix disph/h's group) must be in a fix that integrates
   esph from desph (sphdi_integrators.h), or its thermal energy stays frozen while the pressure
   forces do work (fix nve in place of fix sph); an atom integrated by two fixes (fix sph + fix nve,
   or two energy integrators) is warned about once. */
void PairDISPH::check_time_integration()
{
  std::vector<Fix *> energy_fixes, motion_fixes;
  for (Fix *f : modify->get_fix_list()) {
    if (SPHDI::integrates_internal_energy(f->style)) energy_fixes.push_back(f);
    if (f->time_integrate) motion_fixes.push_back(f);
  }
  const int *mask = atom->mask;
  // gas atoms in no energy fix, in two energy fixes, moved twice; gas atoms
  bigint local[4] = {0, 0, 0, 0};
  for (int i = 0; i < atom->nlocal; i++) {
    if (!fix_h->is_gas(i)) continue;    // dark matter: no esph to integrate
    local[3]++;
    int ne = 0, nm = 0;
    for (Fix *f : energy_fixes) ne += (mask[i] & f->groupbit) ? 1 : 0;
    for (Fix *f : motion_fixes) nm += (mask[i] & f->groupbit) ? 1 : 0;
    if (ne == 0) local[0]++;
    if (ne > 1) local[1]++;
    if (nm > 1) local[2]++;
  }
  bigint count[4];
  MPI_Allreduce(local, count, 4, MPI_LMP_BIGINT, MPI_SUM, world);
  auto names = [](const std::vector<Fix *> &fixes) {
    std::string out;
    for (Fix *f : fixes)
      out += fmt::format("{}fix {} {}", out.empty() ? "" : ", ", f->id, f->style);
    return out.empty() ? std::string("none") : out;
  };
  if (count[0] > 0)
    error->all(FLERR,
               "Pair style disph: {} of {} atoms are in no fix that integrates the internal energy "
               "esph ({}; this run has: {}), so their thermal energy would stay frozen while the "
               "forces do work: use fix sph (fix sph/stationary for particles held in place), or, "
               "to hold esph constant on purpose, fix sph with pair_style disph ... energy fixed{}",
               count[0], count[3], SPHDI::energy_integrator_names(), names(motion_fixes),
               count[3] < atom->natoms
                   ? fmt::format(" (the atoms counted are the gas, group {} of fix "
                                 "disph/h)",
                                 group->names[fix_h->igroup])
                   : std::string());
  std::string warning;
  if (count[1] > 0)
    warning =
        fmt::format("{} atoms have their internal energy esph integrated by more than one fix "
                    "({}): esph advances more than once per step",
                    count[1], names(energy_fixes));
  if (count[2] > 0)
    warning +=
        fmt::format("{}{} atoms are time integrated by more than one fix ({}): their positions "
                    "and velocities advance more than once per step",
                    warning.empty() ? "" : "; ", count[2], names(motion_fixes));
  if (!warning.empty() && warning != double_integration_warned && comm->me == 0)
    error->warning(FLERR, "Pair style disph: " + warning);
  double_integration_warned = warning;
}

double PairDISPH::init_one(int i, int j)
{
  // gamma is per type and LAMMPS has checked every setflag[i][i]: all pairs are set
  setflag[j][i] = setflag[i][j] = 1;
  return cut_global;
}

void PairDISPH::write_restart_settings(FILE *fp)
{
  // flags[3]: the Balsara factor (bit 0), the alpha evolution (bits 1-2) and a start
  // value of alpha_i (bit 3): files of earlier versions hold 0 or 1 there and no
  // switch parameters, or no start value
  const int evolution = static_cast<int>(viscosity_.evolution);
  const int start     = evolution != 0 && viscosity_.alpha_start >= 0.0 ? 1 : 0;
  int flags[5]        = {static_cast<int>(scheme_.formulation), static_cast<int>(kernel_type),
                         gradient_tc92, (viscosity_.balsara ? 1 : 0) | (evolution << 1) | (start << 3),
                         energy_fixed};
  fwrite(flags, sizeof(int), 5, fp);
  fwrite(&viscosity_.alpha, sizeof(double), 1, fp);
  fwrite(&viscosity_.beta, sizeof(double), 1, fp);
  fwrite(&scheme_.exponent, sizeof(double), 1, fp);
  const int signal = static_cast<int>(conduction_.signal);
  fwrite(&conduction_.alpha, sizeof(double), 1, fp);
  fwrite(&signal, sizeof(int), 1, fp);
  if (evolution == 0) return;
  const double params[4] = {viscosity_.alpha_min, viscosity_.alpha_max, viscosity_.decay,
                            viscosity_.alpha_start};
  fwrite(params, sizeof(double), 3 + start, fp);
}

void PairDISPH::read_restart_settings(FILE *fp)
{
  int flags[5], signal = 0;
  double params[4] = {0.0, 0.0, 0.0, -1.0};
  if (comm->me == 0) {
    utils::sfread(FLERR, flags, sizeof(int), 5, fp, nullptr, error);
    utils::sfread(FLERR, &viscosity_.alpha, sizeof(double), 1, fp, nullptr, error);
    utils::sfread(FLERR, &viscosity_.beta, sizeof(double), 1, fp, nullptr, error);
    utils::sfread(FLERR, &scheme_.exponent, sizeof(double), 1, fp, nullptr, error);
    utils::sfread(FLERR, &conduction_.alpha, sizeof(double), 1, fp, nullptr, error);
    utils::sfread(FLERR, &signal, sizeof(int), 1, fp, nullptr, error);
    if ((flags[3] >> 1) & 3)
      utils::sfread(FLERR, params, sizeof(double), 3 + ((flags[3] >> 3) & 1), fp, nullptr, error);
  }
  MPI_Bcast(flags, 5, MPI_INT, 0, world);
  MPI_Bcast(&viscosity_.alpha, 1, MPI_DOUBLE, 0, world);
  MPI_Bcast(&viscosity_.beta, 1, MPI_DOUBLE, 0, world);
  MPI_Bcast(&scheme_.exponent, 1, MPI_DOUBLE, 0, world);
  MPI_Bcast(&conduction_.alpha, 1, MPI_DOUBLE, 0, world);
  MPI_Bcast(&signal, 1, MPI_INT, 0, world);
  conduction_.signal = static_cast<SPHDI::ConductionSignal>(signal);
  MPI_Bcast(params, 4, MPI_DOUBLE, 0, world);
  scheme_.formulation    = static_cast<Formulation>(flags[0]);
  kernel_type            = static_cast<KernelType>(flags[1]);
  gradient_tc92          = flags[2];
  viscosity_.balsara     = (flags[3] & 1) != 0;
  viscosity_.evolution   = static_cast<SPHDI::AlphaEvolution>((flags[3] >> 1) & 3);
  viscosity_.alpha_min   = params[0];
  viscosity_.alpha_max   = params[1];
  viscosity_.decay       = params[2];
  viscosity_.alpha_start = params[3];
  energy_fixed           = flags[4];
}

void PairDISPH::write_restart(FILE *fp)
{
  write_restart_settings(fp);
  fwrite(&gamma[1], sizeof(double), atom->ntypes, fp);
}

void PairDISPH::read_restart(FILE *fp)
{
  read_restart_settings(fp);
  allocate();
  if (comm->me == 0)
    utils::sfread(FLERR, &gamma[1], sizeof(double), atom->ntypes, fp, nullptr, error);
  MPI_Bcast(&gamma[1], atom->ntypes, MPI_DOUBLE, 0, world);
  for (int i = 1; i <= atom->ntypes; i++)
    for (int j = 1; j <= atom->ntypes; j++) setflag[i][j] = 1;
}

void *PairDISPH::extract(const char *name, int &dim)
{
  if (strcmp(name, "gamma") == 0) {
    dim = 1;
    return gamma;
  }
  return nullptr;
}

double PairDISPH::memory_usage()
{
  double bytes = Pair::memory_usage() + 7.0 * nmax * sizeof(double) +
                 (cond_u.capacity() + cond_p.capacity()) * sizeof(double) +
                 active_flags.capacity() + term_flags.capacity();
  for (const auto &buf : thread_rates) bytes += buf.capacity() * sizeof(double);
  return bytes;
}
