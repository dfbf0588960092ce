/* -*- c++ -*- SPH-DI pair style grav/cut: softened Newtonian gravity summed
   directly over the pairs inside a cutoff (no long-range part),
     E_ij = -G m_i m_j S(r_ij, h_ij),   F_i = -G m_i m_j K(r_ij, h_ij) (x_i - x_j),
   with the spline softening of sphdi_softening.h. See doc/pair_grav_cut.rst.
   Base class of pair grav/long, which shares settings, coefficients and restart. */
#ifdef PAIR_CLASS
// clang-format off
PairStyle(grav/cut,PairGravCut);
// clang-format on
#else

#  ifndef SPHDI_PAIR_GRAV_CUT_H
#    define SPHDI_PAIR_GRAV_CUT_H

#    include "atom.h"
#    include "error.h"
#    include "fix_disph_kdk.h"
#    include "force.h"
#    include "neigh_list.h"
#    include "pair.h"

#    include <cmath>
#    include <vector>

namespace LAMMPS_NS {

class PairGravCut : public Pair {
 public:
  PairGravCut(class LAMMPS *);
  ~PairGravCut() override;
  void compute(int, int) override;
  void init_style() override;
  void settings(int, char **) override;
  void coeff(int, char **) override;
  double init_one(int, int) override;
  double single(int, int, int, int, double, double, double, double &) override;
  void write_restart(FILE *) override;
  void read_restart(FILE *) override;
  void write_restart_settings(FILE *) override;
  void read_restart_settings(FILE *) override;
  void write_data(FILE *) override;
  void write_data_all(FILE *) override;
  void *extract(const char *, int &) override;

 protected:
  const char *style_name;    // "grav/cut" or "grav/long", for messages
  int per_pair_cutoff;       // 1: pair_coeff I J [SOFT [CUT]]; 0: pair_coeff I J [SOFT]
  double G;                  // gravitational constant
  double soft_global, cut_global;
  double **soft, **cut;    // per type pair, 1..ntypes
  // fix disph/kdk with forces active (nullptr: forces on all particles)
  const FixDISPHKDK *integrator;
  std::vector<unsigned char> takes_force;    // per atom, owned and ghost: see pair_loop

  // the integrator above, found at init (both styles' init_style)
  void find_integrator();

  void allocate();
  double mass_of(int i) const;
  // the kernels s and k of the pair energy and force below (the softened 1/r and 1/r^3)
  virtual void pair_kernels(double r, double h, double &s, double &k) const;

  // The pair loop of both styles over the half neighbor list, pairs inside cutsq:
  // potential(r, h, s, k) gives, for the softening length h, the kernels s and k of
  // the pair energy -G m_i m_j s and the pair force -G m_i m_j k (r_i - r_j).
  // With fix disph/kdk forces active, on a step that tallies no energy or virial,
  // the pairs of two inactive particles are skipped and a pair of an active and an
  // inactive owned particle gives its force to the active one only (the integrator
  // uses no force of an inactive particle, so the trajectories do not change). A
  // ghost's activity is not known here: with newton on its pair is computed (the
  // owner keeps what it needs), with newton off its owner computes the pair itself.
  template <class Potential> void pair_loop(int eflag, Potential potential);
};

template <class Potential> void PairGravCut::pair_loop(int eflag, Potential potential)
{
  double **x            = atom->x;
  double **f            = atom->f;
  const int *type       = atom->type;
  const double *rmass   = atom->rmass_flag ? atom->rmass : nullptr;
  const double *mass    = atom->mass;
  const int nlocal      = atom->nlocal;
  const int newton_pair = force->newton_pair;
  double ecoul          = 0.0;
  // which atoms take a force (owned: active; ghosts: with newton on), once per
  // call: a byte per atom is read in the pair loop rather than the fix's state
  const FixDISPHKDK *only = evflag ? nullptr : integrator;
  const int nall          = nlocal + atom->nghost;
  takes_force.resize(nall);
  for (int i = 0; i < nlocal; i++) takes_force[i] = !only || only->is_active(i) ? 1 : 0;
  for (int i = nlocal; i < nall; i++) takes_force[i] = newton_pair ? 1 : 0;
  const unsigned char *takes = takes_force.data();

  for (int ii = 0; ii < list->inum; ii++) {
    const int i         = list->ilist[ii];
    const bool active_i = takes[i] != 0;
    const double xi = x[i][0], yi = x[i][1], zi = x[i][2];
    const int itype      = type[i];
    const double gmi     = G * (rmass ? rmass[i] : mass[itype]);
    const double *cutsqi = cutsq[itype];
    const double *softi  = soft[itype];
    const int *jlist     = list->firstneigh[i];
    const int jnum       = list->numneigh[i];
    double fxi = 0.0, fyi = 0.0, fzi = 0.0;

    for (int jj = 0; jj < jnum; jj++) {
      const int j = jlist[jj] & NEIGHMASK;
      // j takes the force: an active owned atom, or a ghost whose owner gets it
      // (without forces active: every owned atom, and ghosts with newton on)
      const bool to_j = takes[j] != 0;
      if (!active_i && !to_j) continue;
      const double delx = xi - x[j][0];
      const double dely = yi - x[j][1];
      const double delz = zi - x[j][2];
      const double rsq  = delx * delx + dely * dely + delz * delz;
      const int jtype   = type[j];
      if (rsq >= cutsqi[jtype]) continue;

      const double h = softi[jtype];
      if (rsq == 0.0 && h == 0.0)
        error->one(FLERR, "Pair {}: atoms {} and {} are at the same position with softening 0",
                   style_name, atom->tag[i], atom->tag[j]);
      double s, k;
      potential(std::sqrt(rsq), h, s, k);
      const double gmm   = gmi * (rmass ? rmass[j] : mass[jtype]);
      const double fpair = -gmm * k;

      fxi += delx * fpair;
      fyi += dely * fpair;
      fzi += delz * fpair;
      if (to_j) {
        f[j][0] -= delx * fpair;
        f[j][1] -= dely * fpair;
        f[j][2] -= delz * fpair;
      }
      if (eflag) ecoul = -gmm * s;
      if (evflag) ev_tally(i, j, nlocal, newton_pair, 0.0, ecoul, fpair, delx, dely, delz);
    }
    if (!active_i) continue;
    f[i][0] += fxi;
    f[i][1] += fyi;
    f[i][2] += fzi;
  }
}

}    // namespace LAMMPS_NS

#  endif
#endif
