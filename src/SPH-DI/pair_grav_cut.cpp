/* SPH-DI pair style grav/cut. See doc/pair_grav_cut.rst.

   pair_style grav/cut G SOFT CUT
   pair_coeff I J [SOFT [CUT]]

   Every pair (i, j) closer than the cutoff adds the spline-softened Newtonian
   interaction (sphdi_softening.h) with the masses of the particles (per type or
   per atom); nothing is added beyond the cutoff, so for a complete sum of an
   isolated system the cutoff must exceed its diameter. The energy is tallied as
   Coulomb-like pair energy (thermo keyword ecoul). */

#include "pair_grav_cut.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "force.h"
#include "memory.h"
#include "modify.h"
#include "neighbor.h"
#include "sphdi_softening.h"
#include "utils.h"

#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;
using SPHDI::SplineSoftening;

PairGravCut::PairGravCut(LAMMPS *lmp) :
    Pair(lmp), style_name("grav/cut"), per_pair_cutoff(1), G(0.0), soft_global(0.0),
    cut_global(0.0), soft(nullptr), cut(nullptr), integrator(nullptr)
{
  restartinfo   = 1;
  single_enable = 1;
  writedata     = 1;
  // central pair forces: the f.r virial is exact
  no_virial_fdotr_compute = 0;
}

PairGravCut::~PairGravCut()
{
  if (allocated) {
    memory->destroy(setflag);
    memory->destroy(cutsq);
    memory->destroy(soft);
    memory->destroy(cut);
  }
}

double PairGravCut::mass_of(int i) const
{
  return atom->rmass_flag ? atom->rmass[i] : atom->mass[atom->type[i]];
}

void PairGravCut::compute(int eflag, int vflag)
{
  ev_init(eflag, vflag);
  // the qualified call is not virtual: the loop inlines this style's kernels
  pair_loop(eflag, [this](double r, double h, double &s, double &k) {
    PairGravCut::pair_kernels(r, h, s, k);
  });
  if (vflag_fdotr) virial_fdotr_compute();
}

void PairGravCut::init_style()
{
  Pair::init_style();
  find_integrator();
}

void PairGravCut::find_integrator()
{
  integrator = nullptr;
  for (Fix *f : modify->get_fix_by_style("^disph/kdk$")) {
    auto *kdk = dynamic_cast<FixDISPHKDK *>(f);
    if (kdk && kdk->active_only()) integrator = kdk;
  }
}

void PairGravCut::allocate()
{
  allocated   = 1;
  const int n = atom->ntypes + 1;
  memory->create(setflag, n, n, "pair:setflag");
  memory->create(cutsq, n, n, "pair:cutsq");
  memory->create(soft, n, n, "pair:soft");
  memory->create(cut, n, n, "pair:cut");
  for (int i = 0; i < n; i++)
    for (int j = 0; j < n; j++) {
      setflag[i][j] = 0;
      soft[i][j]    = 0.0;
      cut[i][j]     = 0.0;
    }
}

/* pair_style grav/cut G SOFT CUT  (grav/long: the same, CUT is the real-space cutoff) */
void PairGravCut::settings(int narg, char **arg)
{
  if (narg != 3)
    error->all(FLERR, "Pair style {}: expected 'pair_style {} G SOFTENING CUTOFF', got {} args",
               style_name, style_name, narg);
  const double g  = utils::numeric(FLERR, arg[0], false, lmp);
  const double h  = utils::numeric(FLERR, arg[1], false, lmp);
  const double rc = utils::numeric(FLERR, arg[2], false, lmp);
  if (!(g > 0.0)) error->all(FLERR, "Pair style {}: G must be > 0, got {}", style_name, arg[0]);
  if (!(h >= 0.0))
    error->all(FLERR, "Pair style {}: SOFTENING must be >= 0, got {}", style_name, arg[1]);
  if (!(rc > 0.0))
    error->all(FLERR, "Pair style {}: CUTOFF must be > 0, got {}", style_name, arg[2]);
  if (h > rc)
    error->all(FLERR,
               "Pair style {}: SOFTENING {} is larger than CUTOFF {}: the softened core would be "
               "cut off",
               style_name, arg[1], arg[2]);
  G           = g;
  soft_global = h;
  cut_global  = rc;

  // as for other LAMMPS pair styles, a new global cutoff resets the explicit ones
  if (allocated) {
    for (int i = 1; i <= atom->ntypes; i++)
      for (int j = i; j <= atom->ntypes; j++)
        if (setflag[i][j]) cut[i][j] = cut_global;
  }
}

/* pair_coeff I J [SOFT [CUT]] (grav/long: pair_coeff I J [SOFT]) */
void PairGravCut::coeff(int narg, char **arg)
{
  const int maxarg = per_pair_cutoff ? 4 : 3;
  if (narg < 2 || narg > maxarg)
    error->all(FLERR, "Pair coeff for {}: expected 'pair_coeff I J {}', got {} args", style_name,
               per_pair_cutoff ? "[SOFTENING [CUTOFF]]" : "[SOFTENING]", narg);
  if (!allocated) allocate();
  int ilo, ihi, jlo, jhi;
  utils::bounds(FLERR, arg[0], 1, atom->ntypes, ilo, ihi, error);
  utils::bounds(FLERR, arg[1], 1, atom->ntypes, jlo, jhi, error);

  double h  = soft_global;
  double rc = cut_global;
  if (narg >= 3) {
    h = utils::numeric(FLERR, arg[2], false, lmp);
    if (!(h >= 0.0))
      error->all(FLERR, "Pair coeff for {}: SOFTENING must be >= 0, got {}", style_name, arg[2]);
  }
  if (narg == 4) {
    rc = utils::numeric(FLERR, arg[3], false, lmp);
    if (!(rc > 0.0))
      error->all(FLERR, "Pair coeff for {}: CUTOFF must be > 0, got {}", style_name, arg[3]);
  }
  if (per_pair_cutoff && h > rc)
    error->all(FLERR,
               "Pair coeff for {}: SOFTENING {} is larger than the cutoff {}: the softened core "
               "would be cut off",
               style_name, h, rc);

  int count = 0;
  for (int i = ilo; i <= ihi; i++)
    for (int j = std::max(jlo, i); j <= jhi; j++) {
      soft[i][j]    = h;
      cut[i][j]     = rc;
      setflag[i][j] = 1;
      count++;
    }
  if (count == 0)
    error->all(FLERR, "Pair coeff for {}: no type pairs in '{} {}'", style_name, arg[0], arg[1]);
}

double PairGravCut::init_one(int i, int j)
{
  if (setflag[i][j] == 0) {
    if (!setflag[i][i] || !setflag[j][j])
      error->all(FLERR, "Pair {}: no coefficients for type pair {} {} (use pair_coeff)", style_name,
                 i, j);
    soft[i][j] = mix_distance(soft[i][i], soft[j][j]);
    cut[i][j]  = mix_distance(cut[i][i], cut[j][j]);
  }
  if (soft[i][j] > cut[i][j])
    error->all(FLERR, "Pair {}: softening {} of type pair {} {} is larger than its cutoff {}",
               style_name, soft[i][j], i, j, cut[i][j]);
  soft[j][i] = soft[i][j];
  cut[j][i]  = cut[i][j];
  return cut[i][j];
}

double PairGravCut::single(int i, int j, int itype, int jtype, double rsq, double, double,
                           double &fforce)
{
  const double h = soft[itype][jtype];
  if (rsq == 0.0 && h == 0.0) {
    fforce = 0.0;
    return 0.0;
  }
  double s, k;
  pair_kernels(std::sqrt(rsq), h, s, k);
  // per-type masses by itype/jtype (pair_write passes placeholder atoms 0 and 1)
  const double mi  = atom->rmass_flag ? atom->rmass[i] : atom->mass[itype];
  const double mj  = atom->rmass_flag ? atom->rmass[j] : atom->mass[jtype];
  const double gmm = G * mi * mj;
  fforce           = -gmm * k;
  return -gmm * s;
}

void PairGravCut::pair_kernels(double r, double h, double &s, double &k) const
{
  s = SplineSoftening::S(r, h);
  k = SplineSoftening::K(r, h);
}

void PairGravCut::write_restart(FILE *fp)
{
  write_restart_settings(fp);
  for (int i = 1; i <= atom->ntypes; i++)
    for (int j = i; j <= atom->ntypes; j++) {
      fwrite(&setflag[i][j], sizeof(int), 1, fp);
      if (setflag[i][j]) {
        fwrite(&soft[i][j], sizeof(double), 1, fp);
        fwrite(&cut[i][j], sizeof(double), 1, fp);
      }
    }
}

void PairGravCut::read_restart(FILE *fp)
{
  read_restart_settings(fp);
  allocate();
  const int me = comm->me;
  for (int i = 1; i <= atom->ntypes; i++)
    for (int j = i; j <= atom->ntypes; j++) {
      if (me == 0) utils::sfread(FLERR, &setflag[i][j], sizeof(int), 1, fp, nullptr, error);
      MPI_Bcast(&setflag[i][j], 1, MPI_INT, 0, world);
      if (setflag[i][j]) {
        if (me == 0) {
          utils::sfread(FLERR, &soft[i][j], sizeof(double), 1, fp, nullptr, error);
          utils::sfread(FLERR, &cut[i][j], sizeof(double), 1, fp, nullptr, error);
        }
        MPI_Bcast(&soft[i][j], 1, MPI_DOUBLE, 0, world);
        MPI_Bcast(&cut[i][j], 1, MPI_DOUBLE, 0, world);
      }
    }
}

void PairGravCut::write_restart_settings(FILE *fp)
{
  fwrite(&G, sizeof(double), 1, fp);
  fwrite(&soft_global, sizeof(double), 1, fp);
  fwrite(&cut_global, sizeof(double), 1, fp);
  fwrite(&mix_flag, sizeof(int), 1, fp);
}

void PairGravCut::read_restart_settings(FILE *fp)
{
  if (comm->me == 0) {
    utils::sfread(FLERR, &G, sizeof(double), 1, fp, nullptr, error);
    utils::sfread(FLERR, &soft_global, sizeof(double), 1, fp, nullptr, error);
    utils::sfread(FLERR, &cut_global, sizeof(double), 1, fp, nullptr, error);
    utils::sfread(FLERR, &mix_flag, sizeof(int), 1, fp, nullptr, error);
  }
  MPI_Bcast(&G, 1, MPI_DOUBLE, 0, world);
  MPI_Bcast(&soft_global, 1, MPI_DOUBLE, 0, world);
  MPI_Bcast(&cut_global, 1, MPI_DOUBLE, 0, world);
  MPI_Bcast(&mix_flag, 1, MPI_INT, 0, world);
}

void PairGravCut::write_data(FILE *fp)
{
  for (int i = 1; i <= atom->ntypes; i++) {
    if (per_pair_cutoff)
      utils::print(fp, "{} {:.17g} {:.17g}\n", i, soft[i][i], cut[i][i]);
    else
      utils::print(fp, "{} {:.17g}\n", i, soft[i][i]);
  }
}

void PairGravCut::write_data_all(FILE *fp)
{
  for (int i = 1; i <= atom->ntypes; i++)
    for (int j = i; j <= atom->ntypes; j++) {
      if (per_pair_cutoff)
        utils::print(fp, "{} {} {:.17g} {:.17g}\n", i, j, soft[i][j], cut[i][j]);
      else
        utils::print(fp, "{} {} {:.17g}\n", i, j, soft[i][j]);
    }
}

/* "G" (scalar), "softening" (per type pair, [i][i] is the softening of type i) */
void *PairGravCut::extract(const char *name, int &dim)
{
  if (strcmp(name, "G") == 0) {
    dim = 0;
    return &G;
  }
  if (strcmp(name, "softening") == 0) {
    dim = 2;
    return soft;
  }
  return nullptr;
}
