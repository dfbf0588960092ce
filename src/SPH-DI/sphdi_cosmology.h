/* SPH-DI: the expanding background of a cosmological run (no LAMMPS inside).

   Friedmann equation for the scale factor a(t) (a = 1 today):
     H(a)^2 = H0^2 E(a)^2,  E^2 = Omega_r a^-4 + Omega_m a^-3 + Omega_k a^-2 + Omega_Lambda,
   with the curvature Omega_k = 1 - Omega_m - Omega_Lambda - Omega_r that the others imply.
   Cosmic time since the big bang t(a) = int_0^a da / (a H), and the integrals the
   comoving integrator needs over a step, all with the same measure dt = d ln a / H:
     drift factor             int dt / a^2   (comoving position x: dx/dt = w / a^2)
     gravity kick factor      int dt / a     (canonical momentum w = a^2 dx/dt)
     hydro kick factor        int dt / a^(3(gamma-1))
   written as kick_integral(a1, a2, p) = int_{a1}^{a2} a^-p dt. Every integral is
   evaluated by adaptive Gauss-Legendre quadrature to a relative accuracy of ~1e-15
   (the integrands are smooth: in ln a for a step, in sqrt(a) for t(a) from a = 0). */
#ifndef SPHDI_COSMOLOGY_H
#define SPHDI_COSMOLOGY_H

#include <stdexcept>

namespace SPHDI {

class Cosmology {
 public:
  // throws std::invalid_argument naming the bad value: H0 <= 0, Omega_m < 0,
  // Omega_r < 0, Omega_m + Omega_r = 0 (no big bang), a universe that stops
  // expanding before a = amax (E^2 <= 0 somewhere in (0, amax])
  Cosmology(double H0, double omega_m, double omega_lambda, double omega_r = 0.0,
            double amax = 1.0);

  double H0() const { return H0_; }
  double omega_m() const { return om_; }
  double omega_lambda() const { return ol_; }
  double omega_r() const { return or_; }
  double omega_k() const { return ok_; }

  double E(double a) const;    // H(a) / H0
  double hubble(double a) const { return H0_ * E(a); }
  // cosmic time since a = 0
  double time(double a) const;
  // the scale factor at cosmic time t (inverse of time(), to ~1e-15 relative)
  double scale_factor(double t) const;
  // int_{a1}^{a2} a^-p dt (a2 < a1 gives the negative)
  double kick_integral(double a1, double a2, double p) const;
  double drift_factor(double a1, double a2) const { return kick_integral(a1, a2, 2.0); }
  double gravity_kick_factor(double a1, double a2) const { return kick_integral(a1, a2, 1.0); }
  double hydro_kick_factor(double a1, double a2, double gamma) const
  {
    return kick_integral(a1, a2, 3.0 * (gamma - 1.0));
  }

 private:
  double H0_, om_, ol_, or_, ok_;
};

/* What pair disph and fix disph/h need to evaluate the SPH equations of a comoving
   run (set by fix disph/cosmo for each force evaluation; the identity otherwise).
   Positions and smoothing lengths are comoving, velocities (atom->v, vest) are
   peculiar, esph = m u_c with the comoving specific energy u_c = a^(3(gamma-1)) u.
   The fix kicks the summed force f (hydro + gravity) and desph with the gravity
   factor int dt/a; each hydro term is scaled to its own factor by the ratios here.
   The time of the run (update->dt) is the cosmic time, a physical time.

   The physical flow of a comoving particle, for the time-dependent viscosity
   switches (their alpha_i evolves in physical time from physical quantities):
     div v = div_c v_pec / a + D H      (the Hubble flow H a x has div_c = D H a)
     |curl v| = |curl_c v_pec| / a      (the Hubble flow has none)
     h = a h_c,  c = a^(-3(gamma-1)/2) c_c,
   with div_c, curl_c the SPH estimates in comoving x of the peculiar velocity and D
   the dimension. Outside a comoving run (a = 1, H = 0) each is the identity, to the
   bit. */
struct ComovingFactors {
  bool active           = false;
  double length_scale   = 1.0;    // a: physical length per comoving length
  double hubble_flow    = 0.0;    // H a: physical v_ij = peculiar v_ij + H a x_ij (comoving x)
  double sound_scale    = 1.0;    // c / c_comoving = a^(-3(gamma-1)/2)
  double pressure_force = 1.0;    // int a^(-3(gamma-1)) dt / int dt/a
  double viscous_force  = 1.0;    // int dt / int dt/a
  double viscous_heat   = 1.0;    // int a^(3(gamma-1)-1) dt / int dt/a

  double physical_divergence(double div_c, int dimension) const
  {
    return (div_c + dimension * hubble_flow) / length_scale;
  }
  double physical_curl(double curl_c) const { return curl_c / length_scale; }
  double physical_length(double l_c) const { return length_scale * l_c; }
  double physical_sound_speed(double c_c) const { return sound_scale * c_c; }
};

}    // namespace SPHDI

#endif
