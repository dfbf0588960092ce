/* SPH-DI artificial conduction of internal energy (Price 2008), doc/theory.md
   section 6.

   For every pair within the larger of the two supports, with the mean kernel
   gradient |gradbar W_ij| = |grad_i W_ij(h_i) + grad_i W_ij(h_j)| / 2 and the
   formulation's mass densities rho (ssph: the kernel sum; disph: m y / x):
     m_i du_i/dt += -alpha_u m_i m_j v_sig^u (u_i - u_j) |gradbar W_ij| / rhobar_ij,
     rhobar_ij = (rho_i + rho_j) / 2.
   The pair weight m_i m_j / rhobar_ij, v_sig^u and |gradbar W_ij| are symmetric in
   (i, j) and (u_i - u_j) is antisymmetric, so the pair's two rates cancel exactly:
   m_i du_i = -m_j du_j pair by pair and the total thermal energy is unchanged to
   round-off. In DISPH rho_i = m_i / dV_i, so the weight is
   2 m_i m_j dV_i dV_j / (m_i dV_j + m_j dV_i), the same weight the artificial
   viscosity uses. Heat flows from the hotter particle to the colder one (the term
   is a diffusion of u with the coefficient alpha_u v_sig^u h).

   Signal speeds:
     price     v_sig^u = sqrt(|P_i - P_j| / rhobar_ij)   (Price 2008): zero for a pair
               in pressure equilibrium, so a contact discontinuity at constant
               pressure is not diffused; where the pressures differ (SSPH's blip at
               a contact, a shock) it smooths u until they agree.
     velocity  v_sig^u = |v_ij . r_ij| / r_ij   (Wadsley, Veeravalli & Couchman
               2008): for flows in hydrostatic equilibrium under gravity, where
               the pressure gradient is physical and must not drive conduction.
   Both are at most of the order of the viscosity's signal velocity, so the CFL
   step of fix disph/dt also bounds the diffusion step.

   Comoving run (fix disph/cosmo, sphdi_cosmology.h): with comoving x, h, the
   comoving u_c = a^(3(gamma-1)) u, rho_c = a^3 rho and grad_c W = a^(D+1) grad W
   (D = 3), the physical rate d u/dt = -sum m_j alpha_u v_sig^u (u_i - u_j) |gradbar W|
   / rhobar becomes
     d u_c,i/dt = (1/a) [-sum_j m_j alpha_u v_sig^u (u_c,i - u_c,j) |gradbar_c W_ij| / rhobar_c,ij]
   with the physical v_sig^u: the bracket is pair_rate of the comoving quantities,
   and its 1/a is the gravity kick factor int dt/a the fix applies to every energy
   rate, so no further factor enters. The price speed of the comoving P_c = a^(3
   gamma) P and rho_c is the physical one over a^(-3(gamma-1)/2), the sound-speed
   factor (comoving_signal_scale); the velocity speed takes the physical approach
   speed, Hubble flow included. The pair's rates still cancel exactly, so the
   conduction moves comoving thermal energy sum m u_c (and so physical sum m u)
   between particles only. */
#ifndef SPHDI_CONDUCTION_H
#define SPHDI_CONDUCTION_H

#include "sphdi_cosmology.h"
#include "sphdi_units.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace SPHDI {

enum class ConductionSignal { PRICE, VELOCITY };

struct Conduction {
  double alpha            = 0.0;    // alpha_u (0: no conduction)
  ConductionSignal signal = ConductionSignal::PRICE;

  bool active() const { return alpha > 0.0; }

  // v_sig^u (distance/time) of a pair: pressures in energy/distance^D, densities
  // in mass/distance^D (|dP|/rho is a specific energy, converted to a speed^2 by
  // the unit style), w_ij = v_ij . r_ij / r_ij
  double signal_speed(double p_i, double p_j, double rho_i, double rho_j, double w_ij,
                      const Units &units) const
  {
    if (signal == ConductionSignal::VELOCITY) return std::fabs(w_ij);
    return std::sqrt(units.speed_squared(2.0 * std::fabs(p_i - p_j) / (rho_i + rho_j)));
  }

  // the pair's m_i du_i/dt (energy/time; m_j du_j/dt is its negative), from the
  // specific energies u (energy/mass), v_sig^u and |gradbar W_ij| (1/distance^(D+1))
  double pair_rate(double m_i, double m_j, double u_i, double u_j, double rho_i, double rho_j,
                   double vsig, double gradbar_abs) const
  {
    return -2.0 * alpha * m_i * m_j * vsig * (u_i - u_j) * gradbar_abs / (rho_i + rho_j);
  }

  // the factor of signal_speed in a comoving run: the price speed of comoving P and
  // rho times it is physical; the velocity speed is given the physical w_ij
  double comoving_signal_scale(const ComovingFactors &cf) const
  {
    return signal == ConductionSignal::PRICE ? cf.sound_scale : 1.0;
  }

  static ConductionSignal parse(const std::string &name)
  {
    if (name == "price") return ConductionSignal::PRICE;
    if (name == "velocity") return ConductionSignal::VELOCITY;
    throw std::invalid_argument(name);
  }
  static const char *name(ConductionSignal s)
  {
    return s == ConductionSignal::PRICE ? "price" : "velocity";
  }
};

}    // namespace SPHDI

#endif
