/* -*- c++ -*- SPH-DI compute disph/atom: the per-particle SPH state, by name:
   h, number density, pressure, rho, u, du/dt, sound speed, div v, |curl v|,
   viscosity switch, grad-h factor A, neighbor count, signal velocity (0 unless
   fix disph/dt asks for it).  Without keywords all 13, in that order. */
#ifdef COMPUTE_CLASS
// clang-format off
ComputeStyle(disph/atom,ComputeDISPHAtom);
// clang-format on
#else

#  ifndef SPHDI_COMPUTE_DISPH_ATOM_H
#    define SPHDI_COMPUTE_DISPH_ATOM_H

#    include "compute.h"

#    include <vector>

namespace LAMMPS_NS {

class ComputeDISPHAtom : public Compute {
 public:
  ComputeDISPHAtom(class LAMMPS *, int, char **);
  ~ComputeDISPHAtom() override;
  void init() override;
  void compute_peratom() override;
  double memory_usage() override;

  static constexpr int NQUANTITIES = 14;
  // the keywords, in the column order of the keyword-less form
  static constexpr const char *KEYWORDS[NQUANTITIES] = {
      "h",    "n",     "P",       "rho",   "u",         "dudt", "c",
      "divv", "curlv", "balsara", "gradh", "neighbors", "vsig", "alpha"};

 private:
  std::vector<int> selected;    // index into KEYWORDS of each output column
  int nmax;
  double **array;
  double *vector;    // the output when a single keyword is given
  class FixDISPHH *fix_h;
  class PairDISPH *pair;
  void state_of(int i, double *row) const;
};

}    // namespace LAMMPS_NS

#  endif
#endif
