/* SPH-DI compute disph/atom. */

#include "compute_disph_atom.h"

#include "atom.h"
#include "error.h"
#include "fix_disph_h.h"
#include "force.h"
#include "memory.h"
#include "modify.h"
#include "pair_disph.h"
#include "update.h"

#include <cstring>
#include <string>

using namespace LAMMPS_NS;

ComputeDISPHAtom::ComputeDISPHAtom(LAMMPS *lmp, int narg, char **arg) :
    Compute(lmp, narg, arg), nmax(0), array(nullptr), vector(nullptr), fix_h(nullptr), pair(nullptr)
{
  for (int iarg = 3; iarg < narg; iarg++) {
    int k = 0;
    while (k < NQUANTITIES && strcmp(arg[iarg], KEYWORDS[k]) != 0) k++;
    if (k == NQUANTITIES) {
      std::string known;
      for (const char *name : KEYWORDS) known += std::string(" ") + name;
      error->all(FLERR, "Compute disph/atom: unknown keyword {} (expected one or more of{})",
                 arg[iarg], known);
    }
    selected.push_back(k);
  }
  if (selected.empty())
    for (int k = 0; k < NQUANTITIES; k++) selected.push_back(k);
  peratom_flag = 1;
  // as compute property/atom: one keyword gives a per-atom vector, more an array
  size_peratom_cols = (narg == 4) ? 0 : static_cast<int>(selected.size());
}

ComputeDISPHAtom::~ComputeDISPHAtom()
{
  memory->destroy(array);
  memory->destroy(vector);
}

void ComputeDISPHAtom::init()
{
  auto fixes = modify->get_fix_by_style("^disph/h$");
  if (fixes.size() != 1) error->all(FLERR, "Compute disph/atom requires fix disph/h");
  fix_h = dynamic_cast<FixDISPHH *>(fixes[0]);
  pair  = dynamic_cast<PairDISPH *>(force->pair_match("^disph$", 0));
  if (!pair) error->all(FLERR, "Compute disph/atom requires pair_style disph");
}

/* every quantity of particle i, in the order of KEYWORDS */
void ComputeDISPHAtom::state_of(int i, double *row) const
{
  const auto &scheme = pair->scheme();
  const double m     = pair->mass_of(i);
  const double gamma = pair->gamma_of(atom->type[i]);
  const double esph  = atom->esph[i];
  const double u     = esph / m;
  row[0]             = fix_h->h[i];
  row[1]             = fix_h->number_density[i];
  row[2]             = scheme.pressure(fix_h->y[i], m, esph, gamma);
  row[3]             = scheme.mass_density(fix_h->y[i], m, esph, gamma);
  row[4]             = u;
  row[5]             = pair->units().esph_rate(atom->desph[i]) / m;
  row[6]             = pair->units().sound_speed(gamma, u);
  row[7]             = fix_h->divv[i];
  row[8]             = fix_h->curlv[i];
  row[9]             = fix_h->balsara[i];
  row[10]            = fix_h->grad_h_factor[i];
  row[11]            = fix_h->neighbors[i];
  row[12]            = fix_h->signal_velocity[i];
  // the alpha_i of a time-dependent switch, else the constant alpha of the pair
  const SPHDI::Viscosity &visc = pair->viscosity();
  row[13]                      = visc.time_dependent() ? fix_h->alpha[i] : visc.alpha;
}

void ComputeDISPHAtom::compute_peratom()
{
  invoked_peratom = update->ntimestep;
  const int ncols = static_cast<int>(selected.size());
  if (atom->nmax > nmax) {
    nmax = atom->nmax;
    if (size_peratom_cols == 0) {
      memory->destroy(vector);
      memory->create(vector, nmax, "disph/atom:vector");
      vector_atom = vector;
    } else {
      memory->destroy(array);
      memory->create(array, nmax, ncols, "disph/atom:array");
      array_atom = array;
    }
  }
  const int *mask = atom->mask;
  double row[NQUANTITIES];
  for (int i = 0; i < atom->nlocal; i++) {
    if ((mask[i] & groupbit) && fix_h->is_gas(i))    // dark matter: zeros
      state_of(i, row);
    else
      for (double &value : row) value = 0.0;
    if (size_peratom_cols == 0)
      vector[i] = row[selected[0]];
    else
      for (int k = 0; k < ncols; k++) array[i][k] = row[selected[k]];
  }
}

double ComputeDISPHAtom::memory_usage()
{
  return static_cast<double>(nmax) * selected.size() * sizeof(double);
}
