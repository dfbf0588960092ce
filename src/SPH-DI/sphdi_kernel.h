/* SPH-DI smoothing kernels.

   Every kernel is written as W(r, h) = sigma_D / h^D * w(s), s = r / h, with compact
   support s < 2 (support radius H = 2h for all kernels, so the neighbor-count
   constraint V_D (2h)^D yt/xt = NNGB of fix disph/h means the same for each kernel).
   The kernel is the only place that knows w(s), its derivative and the normalisations;
   pair disph and fix disph/h use the same kernel for sums and gradients.

   - cubic spline (M4, Monaghan & Lattanzio 1985), optionally with the Thomas &
     Couchman (1992) gradient: dw/ds is held at its value -1 at s = 2/3 for s < 2/3
     (W itself, used in all sums and in dW/dh, is unchanged);
   - Wendland C2 and C4 (Wendland 1995; Dehnen & Aly 2012), q = s/2.
*/
#ifndef SPHDI_KERNEL_H
#define SPHDI_KERNEL_H

#include <cmath>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>

namespace SPHDI {

constexpr double PI = 3.14159265358979323846;

enum class KernelType { CUBIC, WENDLAND_C2, WENDLAND_C4 };

// volume of the unit D-ball, V_D: the constraint is V_D (2h)^D yt/xt = NNGB
inline double unit_ball_volume(int dim)
{
  return dim == 3 ? 4.0 * PI / 3.0 : (dim == 2 ? PI : 2.0);
}

inline double ipow(double x, int n)
{
  double r = 1.0;
  for (int k = 0; k < n; ++k) r *= x;
  return r;
}

// the dimensionless shape w(s) of each kernel and its exact derivative dw/ds,
// as compile-time types so that hot loops can be instantiated per kernel.
// w_dw(s, w, dw) gives both at once without a branch (the pieces are computed and
// selected, so a loop over many s vectorises): the same values as w(s) and dw(s),
// to the bit
template <KernelType T> struct Shape;

template <> struct Shape<KernelType::CUBIC> {
  static double w(double s)
  {
    if (s >= 2.0) return 0.0;
    if (s < 1.0) return 1.0 - 1.5 * s * s + 0.75 * s * s * s;
    const double t = 2.0 - s;
    return 0.25 * t * t * t;
  }
  static double dw(double s)
  {
    if (s >= 2.0) return 0.0;
    if (s < 1.0) return -3.0 * s + 2.25 * s * s;
    const double t = 2.0 - s;
    return -0.75 * t * t;
  }
  static void w_dw(double s, double &w, double &dw)
  {
    const double t     = 2.0 - s;
    const double w_in  = 1.0 - 1.5 * s * s + 0.75 * s * s * s;
    const double dw_in = -3.0 * s + 2.25 * s * s;
    const double w_out = 0.25 * t * t * t, dw_out = -0.75 * t * t;
    const bool inner = s < 1.0, outside = s >= 2.0;
    w  = outside ? 0.0 : (inner ? w_in : w_out);
    dw = outside ? 0.0 : (inner ? dw_in : dw_out);
  }
};

template <> struct Shape<KernelType::WENDLAND_C2> {    // q = s/2
  static double w(double s)
  {
    if (s >= 2.0) return 0.0;
    const double q = 0.5 * s, t = 1.0 - q, t2 = t * t;
    return t2 * t2 * (1.0 + 4.0 * q);
  }
  static double dw(double s)
  {
    if (s >= 2.0) return 0.0;
    const double q = 0.5 * s, t = 1.0 - q;
    return -10.0 * q * t * t * t;
  }
  static void w_dw(double s, double &w, double &dw)
  {
    const double q = 0.5 * s, t = 1.0 - q, t2 = t * t;
    const bool outside = s >= 2.0;
    w                  = outside ? 0.0 : t2 * t2 * (1.0 + 4.0 * q);
    dw                 = outside ? 0.0 : -10.0 * q * t * t * t;
  }
};

template <> struct Shape<KernelType::WENDLAND_C4> {    // q = s/2
  static double w(double s)
  {
    if (s >= 2.0) return 0.0;
    const double q = 0.5 * s, t = 1.0 - q, t2 = t * t;
    return t2 * t2 * t2 * (1.0 + 6.0 * q + (35.0 / 3.0) * q * q);
  }
  static double dw(double s)
  {
    if (s >= 2.0) return 0.0;
    const double q = 0.5 * s, t = 1.0 - q, t2 = t * t;
    return -(28.0 / 3.0) * q * t2 * t2 * t * (1.0 + 5.0 * q);
  }
  static void w_dw(double s, double &w, double &dw)
  {
    const double q = 0.5 * s, t = 1.0 - q, t2 = t * t;
    const bool outside = s >= 2.0;
    w                  = outside ? 0.0 : t2 * t2 * t2 * (1.0 + 6.0 * q + (35.0 / 3.0) * q * q);
    dw                 = outside ? 0.0 : -(28.0 / 3.0) * q * t2 * t2 * t * (1.0 + 5.0 * q);
  }
};

// the gradient shape used for forces: TC92 holds dw/ds at -1 for s < 2/3
template <KernelType T, bool TC92> inline double gradient_shape(double s)
{
  if constexpr (TC92) {
    if (s < 2.0 / 3.0) return -1.0;
  }
  return Shape<T>::dw(s);
}

// the same without a branch (for the vectorised pair loop)
template <KernelType T, bool TC92> inline double gradient_shape_select(double s)
{
  double w, dw;
  Shape<T>::w_dw(s, w, dw);
  if constexpr (TC92) return s < 2.0 / 3.0 ? -1.0 : dw;
  return dw;
}

// call f.template operator()<T>() with the kernel type as a compile-time value
template <typename F> decltype(auto) with_kernel_type(KernelType type, F &&f)
{
  switch (type) {
    case KernelType::WENDLAND_C2:
      return f(std::integral_constant<KernelType, KernelType::WENDLAND_C2>());
    case KernelType::WENDLAND_C4:
      return f(std::integral_constant<KernelType, KernelType::WENDLAND_C4>());
    default:
      return f(std::integral_constant<KernelType, KernelType::CUBIC>());
  }
}

class Kernel {
 public:
  static constexpr double support = 2.0;    // W = 0 for r >= support * h

  Kernel(KernelType type, int dim, bool tc92_gradient) :
      type_(type), dim_(dim), tc92_(tc92_gradient && type == KernelType::CUBIC)
  {
    if (dim != 2 && dim != 3) throw std::invalid_argument("kernel dimension must be 2 or 3");
    sigma_ = normalisation(type, dim);
  }

  KernelType type() const { return type_; }
  int dim() const { return dim_; }
  bool tc92() const { return tc92_; }
  double sigma() const { return sigma_; }

  // dimensionless shape w(s) and its exact derivative dw/ds
  double w(double s) const
  {
    switch (type_) {
      case KernelType::CUBIC:
        return Shape<KernelType::CUBIC>::w(s);
      case KernelType::WENDLAND_C2:
        return Shape<KernelType::WENDLAND_C2>::w(s);
      case KernelType::WENDLAND_C4:
        return Shape<KernelType::WENDLAND_C4>::w(s);
    }
    return 0.0;
  }

  double dw(double s) const
  {
    switch (type_) {
      case KernelType::CUBIC:
        return Shape<KernelType::CUBIC>::dw(s);
      case KernelType::WENDLAND_C2:
        return Shape<KernelType::WENDLAND_C2>::dw(s);
      case KernelType::WENDLAND_C4:
        return Shape<KernelType::WENDLAND_C4>::dw(s);
    }
    return 0.0;
  }

  // W(r, h)
  double W(double r, double h) const
  {
    const double hinv = 1.0 / h;
    return sigma_ * ipow(hinv, dim_) * w(r * hinv);
  }

  // dW/dr used in grad_i W_ij = dW/dr * (r_i - r_j)/r  (TC92 if enabled), with the
  // gradient_shape of the force loops
  double dWdr(double r, double h) const
  {
    const double hinv = 1.0 / h;
    const double s    = r * hinv;
    const double g    = with_kernel_type(type_, [&](auto kernel_type) {
      constexpr KernelType T = decltype(kernel_type)::value;
      return tc92_ ? gradient_shape<T, true>(s) : gradient_shape<T, false>(s);
    });
    return sigma_ * ipow(hinv, dim_ + 1) * g;
  }

  // dW/dh = -sigma h^-(D+1) [D w(s) + s w'(s)]  (always the exact derivative of W)
  double dWdh(double r, double h) const
  {
    const double hinv = 1.0 / h;
    const double s    = r * hinv;
    return -sigma_ * ipow(hinv, dim_ + 1) * (dim_ * w(s) + s * dw(s));
  }

  static double normalisation(KernelType type, int dim)
  {
    switch (type) {
      case KernelType::CUBIC:
        return dim == 3 ? 1.0 / PI : 10.0 / (7.0 * PI);
      case KernelType::WENDLAND_C2:    // 21/(2 pi H^3), 7/(pi H^2) with H = 2h
        return dim == 3 ? 21.0 / (16.0 * PI) : 7.0 / (4.0 * PI);
      case KernelType::WENDLAND_C4:    // 495/(32 pi H^3), 9/(pi H^2)
        return dim == 3 ? 495.0 / (256.0 * PI) : 9.0 / (4.0 * PI);
    }
    return 0.0;
  }

  // "cubic", "wendland2", "wendland4" -> type; throws std::invalid_argument otherwise
  static KernelType parse(const std::string &name)
  {
    if (name == "cubic") return KernelType::CUBIC;
    if (name == "wendland2") return KernelType::WENDLAND_C2;
    if (name == "wendland4") return KernelType::WENDLAND_C4;
    throw std::invalid_argument(name);
  }
  static const char *name(KernelType type)
  {
    switch (type) {
      case KernelType::CUBIC:
        return "cubic";
      case KernelType::WENDLAND_C2:
        return "wendland2";
      case KernelType::WENDLAND_C4:
        return "wendland4";
    }
    return "unknown";
  }

 private:
  KernelType type_;
  int dim_;
  bool tc92_;
  double sigma_;
};

}    // namespace SPHDI

#endif
