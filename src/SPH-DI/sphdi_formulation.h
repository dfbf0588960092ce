/* SPH-DI: the choice of volume element (Hopkins 2013, general Lagrangian SPH).

   A particle's volume element is dV_i = x_i / y_i with y_i = sum_j x_j W_ij(h_i);
   the smoothing length solves V_D (2 h_i)^D yt_i / xt_i = NNGB with
   yt_i = sum_j xt_j W_ij(h_i). The two schemes differ only here:

     ssph  (Springel & Hernquist 2002): x = m, xt = m, y = rho, P = (gamma-1) rho u
     disph (Saitoh & Makino 2013):      x = (gamma-1) m u, xt = 1, y = P (smoothed
                                        pressure), rho = P / ((gamma-1) u)

   and, for strong shocks, DISPH with a power k of the energy (Saitoh & Makino 2013,
   sec. 2.3; their y ~ P^k): x = ((gamma-1) m u)^k, y = sum_j x_j W_ij,
   P_i = (gamma-1) m_i u_i y_i / x_i, rho_i = m_i y_i / x_i (k = 1 is DISPH; k -> 0
   weights every particle alike, as the number-density SPH of Ritchie & Thomas 2001).

   Per particle the pair force needs q_i = x_i P_i / y_i^2 and the grad-h factor
   A_i = (h_i/(D yt_i) dy_i/dh_i) / (1 + h_i/(D yt_i) dyt_i/dh_i), so that
   x_i x_j P_i/y_i^2 f_ij = q_i (x_j - xt_j A_i) (doc/theory.md, section 5).
   Energies are per particle in LAMMPS: esph = m u.
*/
#ifndef SPHDI_FORMULATION_H
#define SPHDI_FORMULATION_H

#include <cmath>
#include <stdexcept>
#include <string>

namespace SPHDI {

enum class Formulation { SSPH, DISPH };

struct Scheme {
  Formulation formulation;
  double exponent = 1.0;    // k of x = ((gamma-1) m u)^k for disph

  // x_i, the numerator of the volume element
  double volume_weight(double mass, double esph, double gamma) const
  {
    if (formulation == Formulation::SSPH) return mass;
    const double energy = (gamma - 1.0) * esph;
    return exponent == 1.0 ? energy : std::pow(energy, exponent);
  }

  // xt_i, the weight of the number-density-like sum that fixes h
  double constraint_weight(double mass) const
  {
    return formulation == Formulation::DISPH ? 1.0 : mass;
  }

  // P_i = (gamma-1) m_i u_i / dV_i from the sum y_i
  double pressure(double y, double mass, double esph, double gamma) const
  {
    if (formulation == Formulation::SSPH) return (gamma - 1.0) * y * esph / mass;
    if (exponent == 1.0) return y;
    const double energy = (gamma - 1.0) * esph;
    return energy * y / volume_weight(mass, esph, gamma);
  }

  // rho_i = m_i / dV_i = m_i y_i / x_i
  double mass_density(double y, double mass, double esph, double gamma) const
  {
    return formulation == Formulation::DISPH ? y * mass / volume_weight(mass, esph, gamma) : y;
  }

  // A_i from the sums and their h-derivatives
  static double grad_h_factor(int dim, double h, double dy_dh, double yt, double dyt_dh)
  {
    const double a = h / (dim * yt);
    return a * dy_dh / (1.0 + a * dyt_dh);
  }

  // the exponent chosen from the scene: the largest k <= 1 for which the volume
  // weights x = ((gamma-1) m u)^k of a gas whose (gamma-1) m u spans a factor
  // energy_ratio (max/min >= 1) span at most the factor contrast (> 1)
  static double exponent_for_contrast(double energy_ratio, double contrast)
  {
    if (!(energy_ratio > contrast)) return 1.0;
    return std::log(contrast) / std::log(energy_ratio);
  }

  static Formulation parse(const std::string &name);
};

inline Formulation Scheme::parse(const std::string &name)
{
  if (name == "disph") return Formulation::DISPH;
  if (name == "ssph") return Formulation::SSPH;
  throw std::invalid_argument(name);
}

}    // namespace SPHDI

#endif
