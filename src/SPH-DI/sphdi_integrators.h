/* SPH-DI: the fix styles that integrate the internal energy esph of atom_style
   sph from the desph that pair disph computes. A run in which an atom is in none
   of them would keep its thermal energy frozen (e.g. fix nve moves x and v only),
   so pair disph refuses it. Add a new energy integrator here, in this one list. */
#ifndef SPHDI_INTEGRATORS_H
#define SPHDI_INTEGRATORS_H

#include <string>

namespace SPHDI {

// LAMMPS' SPH package: sph (x, v, vest, esph, rho), sph/stationary (esph, rho);
// this package: disph/kdk (x, v, vest, esph) and disph/cosmo (comoving x, v, vest, esph)
inline constexpr const char *ENERGY_INTEGRATORS[] = {"sph", "sph/stationary", "disph/kdk",
                                                     "disph/cosmo"};

inline bool integrates_internal_energy(const std::string &fix_style)
{
  for (const char *style : ENERGY_INTEGRATORS)
    if (fix_style == style) return true;
  return false;
}

// "fix sph, fix sph/stationary": the list for messages
inline std::string energy_integrator_names()
{
  std::string out;
  for (const char *style : ENERGY_INTEGRATORS)
    out += (out.empty() ? "fix " : ", fix ") + std::string(style);
  return out;
}

}    // namespace SPHDI

#endif
