/* SPH-DI pair style grav/long. See doc/pair_grav_long.rst.

   pair_style grav/long G SOFT CUT
   pair_coeff I J [SOFT]

   Real-space part of softened gravity with a long-range kspace solver:
     E_ij = -G m_i m_j [S(r, h) - L_S(r)],   F_i = -G m_i m_j [K(r, h) - L_K(r)] (x_i - x_j)
   for r < CUT, where S, K are the spline-softened 1/r and 1/r^3 and L_S, L_K the
   long-range parts the kspace style computes (sphdi_softening.h). The kspace style
   then works on the charges q_i = m_i sqrt(G/qqrd2e) with prefactor scale = -1, so
   real + reciprocal space add up to -G m_i m_j S(r, h) for every pair (plus the
   periodic images and the uniform background of periodic solvers). */

#include "pair_grav_long.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "fix.h"
#include "force.h"
#include "kspace.h"
#include "modify.h"
#include "neighbor.h"
#include "sphdi_softening.h"
#include "utils.h"

#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;
using SPHDI::EwaldSplit;
using SPHDI::SplineSoftening;

namespace {
// relative tolerance for "this charge is the one grav/long sets from the mass"
constexpr double CHARGE_TOL = 1.0e-10;
// pair styles that put their own meaning on atom charges
const char *const CHARGE_PAIR_STYLES[] = {"coul", "tip4p",   "dipole", "reax",
                                          "comb", "streitz", "smtbq"};
// fixes that set or use charges
const char *const CHARGE_FIXES[] = {"^qeq", "^efield", "^qtpie", "^acks2"};
}    // namespace

PairGravLong::PairGravLong(LAMMPS *lmp) :
    PairGravCut(lmp), split(Split::EWALD), cut_coul(0.0), g_ewald(0.0), msm_dgamma0(0.0),
    assigned_factor(0.0), kspace_scale(nullptr), compute_seconds(0.0), compute_calls(0)
{
  style_name      = "grav/long";
  per_pair_cutoff = 0;
  ewaldflag = pppmflag = msmflag = 1;
}

/* pair_style grav/long G SOFT CUT */
void PairGravLong::settings(int narg, char **arg)
{
  PairGravCut::settings(narg, arg);
  cut_coul = cut_global;
}

void PairGravLong::read_restart_settings(FILE *fp)
{
  PairGravCut::read_restart_settings(fp);
  cut_coul = cut_global;
}

double PairGravLong::charge_factor() const
{
  // q^2 qqrd2e / r must equal G m^2 / r, with qqrd2e = qqr2e / dielectric
  return std::sqrt(G * force->dielectric / force->qqr2e);
}

/* q_i = m_i sqrt(G/qqrd2e) for the owned atoms. With assign, a zero charge is set
   (and one this style set before for another G or dielectric is updated); a
   different non-zero charge is left alone. Returns the smallest ID of an atom
   whose charge is not the gravitational one (0 if none), local to this rank. */
tagint PairGravLong::scan_charges(bool assign, double &q_found, double &q_expected)
{
  double *q           = atom->q;
  const tagint *tag   = atom->tag;
  const double factor = charge_factor();
  tagint bad          = 0;
  for (int i = 0; i < atom->nlocal; i++) {
    const double m        = mass_of(i);
    const double expected = factor * m;
    // zero, or left by this pair style for an earlier G or dielectric
    if (assign && (q[i] == 0.0 || (assigned_factor > 0.0 && std::fabs(q[i] - assigned_factor * m) <=
                                                                CHARGE_TOL * assigned_factor * m)))
      q[i] = expected;
    if (std::fabs(q[i] - expected) > CHARGE_TOL * std::fabs(expected)) {
      if (bad == 0 || tag[i] < bad) {
        bad        = tag[i];
        q_found    = q[i];
        q_expected = expected;
      }
    }
  }
  return bad;
}

/* Called through extract("cut_coul") by Ewald/PPPM/MSM init(), on every rank,
   right before the solver sums the charges and estimates its parameters: the
   charges must be the gravitational ones by then. A self-gravitating system is
   never "neutral": periodic solvers then act with a uniform negative background
   (their warning is silenced, the doc says so); MSM refuses non-neutral systems
   unless told otherwise, which is exact for open boundaries only. */
void PairGravLong::prepare_kspace()
{
  if (!force->kspace || !atom->q_flag || !(G > 0.0)) return;
  if (!(force->dielectric > 0.0))
    error->all(FLERR,
               "Pair style grav/long needs a positive dielectric constant, got {}: the sign of "
               "gravity is set by grav/long itself",
               force->dielectric);
  KSpace *kspace = force->kspace;
  if (kspace->msmflag && (domain->xperiodic || domain->yperiodic || domain->zperiodic))
    error->all(FLERR,
               "Pair grav/long with kspace_style {} needs open boundaries (boundary f f f): "
               "periodic MSM is undefined for a system of one sign of mass; use kspace_style "
               "pppm for periodic boxes",
               force->kspace_style);
  kspace->warn_nonneutral = 2;    // "already warned": no message, no error
  double qf = 0.0, qe = 0.0;
  scan_charges(true, qf, qe);
  assigned_factor = charge_factor();
}

/* collective: stop if any atom has a charge that is not m sqrt(G/qqrd2e) */
void PairGravLong::check_charges()
{
  double qf = 0.0, qe = 0.0;
  const tagint bad_local = scan_charges(false, qf, qe);
  tagint mine            = bad_local ? bad_local : MAXTAGINT;
  tagint bad;
  MPI_Allreduce(&mine, &bad, 1, MPI_LMP_TAGINT, MPI_MIN, world);
  if (bad == MAXTAGINT) return;
  int owner_local = (bad_local == bad) ? comm->me : -1, owner;
  MPI_Allreduce(&owner_local, &owner, 1, MPI_INT, MPI_MAX, world);
  double vals[2] = {qf, qe};
  MPI_Bcast(vals, 2, MPI_DOUBLE, owner, world);
  error->all(FLERR,
             "Pair grav/long: atom {} has charge {} but gravity needs q = m sqrt(G/qqrd2e) = {}. "
             "grav/long sets the charges from the masses itself: do not set charges (set, data "
             "file, fix qeq, ...); after changing G or a mass, reset them with 'set group all "
             "charge 0'",
             bad, vals[0], vals[1]);
}

void PairGravLong::check_no_charge_styles()
{
  for (const char *style : CHARGE_PAIR_STYLES) {
    Pair *other = force->pair_match(style, 0, 1);
    if (other && other != this)
      error->all(FLERR,
                 "Pair grav/long cannot be combined with pair style {} ('{}'): the atom charges "
                 "are the masses of gravity, there is no room for electrostatics",
                 force->pair_match_ptr(other) ? force->pair_match_ptr(other) : style, style);
  }
  for (const char *fixstyle : CHARGE_FIXES) {
    auto fixes = modify->get_fix_by_style(fixstyle);
    if (!fixes.empty())
      error->all(FLERR,
                 "Pair grav/long cannot be combined with fix {} (style {}): it sets or uses the "
                 "atom charges, which grav/long uses for the masses",
                 fixes[0]->id, fixes[0]->style);
  }
}

void PairGravLong::init_style()
{
  if (!atom->q_flag)
    error->all(FLERR, "Pair style grav/long requires atom attribute q for the kspace solver (e.g. "
                      "atom_style hybrid sph charge); the charges are set from the masses");
  if (!force->kspace)
    error->all(FLERR,
               "Pair style grav/long requires a kspace style (kspace_style pppm or ewald for "
               "periodic boxes, msm for open boundaries); for a direct sum use pair style "
               "grav/cut");
  KSpace *kspace = force->kspace;
  if (kspace->dispersionflag || kspace->tip4pflag || kspace->dipoleflag || kspace->spinflag ||
      !(kspace->ewaldflag || kspace->pppmflag || kspace->msmflag))
    error->all(FLERR,
               "Pair style grav/long: kspace style {} is not a plain point-charge solver; use "
               "ewald, pppm or msm",
               force->kspace_style);
  if (!(force->dielectric > 0.0))
    error->all(FLERR,
               "Pair style grav/long needs a positive dielectric constant, got {}: the sign of "
               "gravity is set by grav/long itself",
               force->dielectric);
  check_no_charge_styles();
  check_charges();

  // like "charges" attract: flip the sign of everything the solver computes
  kspace_scale = static_cast<double *>(kspace->extract("scale"));
  if (!kspace_scale)
    error->all(FLERR, "Pair style grav/long: kspace style {} does not expose its 'scale'",
               force->kspace_style);
  *kspace_scale = -1.0;

  if (kspace->msmflag) {
    split       = Split::MSM;
    msm_dgamma0 = kspace->get_dgcons()[kspace->order / 2][0];
  } else {
    split = Split::EWALD;
  }
  g_ewald = kspace->g_ewald;
  neighbor->add_request(this);
  find_integrator();
}

double PairGravLong::init_one(int i, int j)
{
  if (setflag[i][j] == 0) {
    if (!setflag[i][i] || !setflag[j][j])
      error->all(FLERR, "Pair grav/long: no coefficients for type pair {} {} (use pair_coeff)", i,
                 j);
    soft[i][j] = mix_distance(soft[i][i], soft[j][j]);
  }
  // MSM may have enlarged cut_coul during its init (through extract("cut_coul"))
  if (soft[i][j] > cut_coul)
    error->all(FLERR,
               "Pair grav/long: softening {} of type pair {} {} is larger than the real-space "
               "cutoff {}",
               soft[i][j], i, j, cut_coul);
  soft[j][i] = soft[i][j];
  cut[i][j] = cut[j][i] = cut_coul;
  return cut_coul;
}

void PairGravLong::pair_kernels(double r, double h, double &s, double &k) const
{
  if (split == Split::EWALD) {
    if (r >= h) {
      s = EwaldSplit::S_short(r, g_ewald);
      k = EwaldSplit::K_short(r, g_ewald);
    } else {
      s = SplineSoftening::S(r, h) - EwaldSplit::S_long(r, g_ewald);
      k = SplineSoftening::K(r, h) - EwaldSplit::K_long(r, g_ewald);
    }
  } else {
    // MSM: long-range part gamma(rho)/a of 1/r, rho = r/a < 1 inside the cutoff
    const double ainv        = 1.0 / cut_coul;
    const double rho         = r * ainv;
    const double dg_over_rho = rho > 1.0e-8 ? force->kspace->dgamma(rho) / rho : msm_dgamma0;
    s                        = SplineSoftening::S(r, h) - force->kspace->gamma(rho) * ainv;
    k                        = SplineSoftening::K(r, h) + dg_over_rho * ainv * ainv * ainv;
  }
}

void PairGravLong::compute(int eflag, int vflag)
{
  const double start = MPI_Wtime();
  ev_init(eflag, vflag);
  if (kspace_scale && *kspace_scale != -1.0)
    error->all(FLERR,
               "Pair grav/long: the prefactor 'scale' of kspace style {} was changed to {} "
               "(fix adapt kspace?); gravity needs -1",
               force->kspace_style, *kspace_scale);

  pair_loop(eflag, [this](double r, double h, double &s, double &k) {
    PairGravLong::pair_kernels(r, h, s, k);
  });
  if (vflag_fdotr) virial_fdotr_compute();
  compute_seconds += MPI_Wtime() - start;
  compute_calls++;
}

/* the end-of-run line of the short-range force's wall time (the slowest rank),
   so that it can be told apart from the other sub-styles of pair hybrid */
void PairGravLong::finish()
{
  double slowest;
  MPI_Allreduce(&compute_seconds, &slowest, 1, MPI_DOUBLE, MPI_MAX, world);
  if (comm->me == 0 && compute_calls > 0)
    utils::logmesg(lmp,
                   "Pair grav/long: {:.6g} s in {} short-range force evaluations of this run "
                   "(slowest rank)\n",
                   slowest, compute_calls);
  compute_seconds = 0.0;
  compute_calls   = 0;
}

/* "cut_coul" is what every Coulomb kspace solver asks for first in its init():
   the hook that makes the charges gravitational before the solver reads them */
void *PairGravLong::extract(const char *name, int &dim)
{
  if (strcmp(name, "cut_coul") == 0) {
    prepare_kspace();
    dim = 0;
    return &cut_coul;
  }
  return PairGravCut::extract(name, dim);
}
