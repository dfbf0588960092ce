"""The self-similar Sedov-Taylor point explosion (pure numpy).

Energy E released at t = 0 at the origin of a cold uniform gas of density rho1
(planar j = 1, cylindrical j = 2, spherical j = 3; in a 2-D simulation E is the
energy per unit length of the cylinder).  The shock radius is

    R(t) = xi0 (E t^2 / rho1)^(1/(j+2)),

and behind it density, velocity and pressure are self-similar in lambda = r/R.

The profile is the closed-form solution of Kamm & Timmes (2007, LA-UR-07-2849,
"On efficient generation of numerically robust Sedov solutions"), standard
(non-singular) case, uniform ambient density (omega = 0).  It is parametrised by
the reduced velocity V, from V0 = 2/((j+2) gamma) (the centre) to
V2 = 4/((j+2)(gamma+1)) (the shock):

    x1 = a V,  x2 = b (c V - 1),  x3 = d (1 - e V),  x4 = b (1 - c V / gamma)
    lambda = x1^-alpha0  x2^-alpha2  x3^-alpha1
    v/v2   = x1 lambda
    rho/rho2 = x2^alpha3 x3^alpha4 x4^alpha5
    p/p2   = x1^(j alpha0) x3^(alpha4 - 2 alpha1) x4^(1 + alpha5)

with a = (j+2)(gamma+1)/4, b = (gamma+1)/(gamma-1), c = (j+2) gamma/2,
d = (j+2)(gamma+1)/((j+2)(gamma+1) - 2(2 + j(gamma-1))), e = (2 + j(gamma-1))/2,
alpha0 = 2/(j+2), alpha2 = -(gamma-1)/(2(gamma-1) + j),
alpha1 = (j+2) gamma/(2 + j(gamma-1)) [2 j (2-gamma)/(gamma (j+2)^2) - alpha2],
alpha3 = j/(2(gamma-1) + j), alpha4 = (j+2) alpha1 / (2-gamma),
alpha5 = -2/(2-gamma).  The strong-shock jump gives the post-shock state
rho2 = b rho1, v2 = 2 U/(gamma+1), p2 = 2 rho1 U^2/(gamma+1) with the shock
speed U = dR/dt = 2 R/((j+2) t).

xi0 follows from the energy integral

    E = sigma_j rho1 U^2 R^j  Int_0^1 [ b/2 (2/(gamma+1))^2 g f^2 + 2 h/((gamma+1)(gamma-1)) ] lambda^(j-1) dlambda

(sigma_j = 2, 2 pi, 4 pi; g, f, h the ratios above), i.e.
xi0 = (4 sigma_j I / (j+2)^2)^(-1/(j+2)).  For gamma = 5/3: xi0 = 1.15167
(spherical), 1.15378 (cylindrical); for gamma = 1.4: 1.03277 and 1.00402.

:func:`xi0_ode` integrates the Sedov ODEs directly (an independent check used
by the tests).
"""
import functools

import numpy as np

_SIGMA = {1: 2.0, 2: 2.0 * np.pi, 3: 4.0 * np.pi}


def _coefficients(gamma, j):
    g = float(gamma)
    if not g > 1.0:
        raise ValueError(f"gamma must be > 1, got {gamma}")
    if j not in (1, 2, 3):
        raise ValueError("geometry j must be 1, 2 or 3")
    if abs(j * (2.0 - g)) < 1e-12:
        raise ValueError("gamma = 2 with this geometry is a singular case of the solution")
    a = (j + 2) * (g + 1) / 4.0
    b = (g + 1) / (g - 1)
    c = (j + 2) * g / 2.0
    d = (j + 2) * (g + 1) / ((j + 2) * (g + 1) - 2.0 * (2.0 + j * (g - 1)))
    e = (2.0 + j * (g - 1)) / 2.0
    alpha0 = 2.0 / (j + 2)
    alpha2 = -(g - 1) / (2.0 * (g - 1) + j)
    alpha1 = (j + 2) * g / (2.0 + j * (g - 1)) * (2.0 * j * (2.0 - g) / (g * (j + 2) ** 2) - alpha2)
    alpha3 = j / (2.0 * (g - 1) + j)
    alpha4 = (j + 2) * j / (j * (2.0 - g)) * alpha1
    alpha5 = -2.0 * j / (j * (2.0 - g))
    return dict(a=a, b=b, c=c, d=d, e=e, alpha0=alpha0, alpha1=alpha1, alpha2=alpha2,
                alpha3=alpha3, alpha4=alpha4, alpha5=alpha5, V0=2.0 / ((j + 2) * g),
                V2=4.0 / ((j + 2) * (g + 1)))


def _profile_of_V(V, gamma, j):
    """(lambda, v/v2, rho/rho2, p/p2) at reduced velocities V in (V0, V2]."""
    k = _coefficients(gamma, j)
    V = np.asarray(V, dtype=float)
    x1 = k["a"] * V
    x2 = k["b"] * (k["c"] * V - 1.0)
    x3 = k["d"] * (1.0 - k["e"] * V)
    x4 = k["b"] * (1.0 - k["c"] * V / gamma)
    with np.errstate(divide="ignore", invalid="ignore"):
        lam = x1 ** -k["alpha0"] * x2 ** -k["alpha2"] * x3 ** -k["alpha1"]
        f = x1 * lam
        g = x2 ** k["alpha3"] * x3 ** k["alpha4"] * x4 ** k["alpha5"]
        h = x1 ** (j * k["alpha0"]) * x3 ** (k["alpha4"] - 2.0 * k["alpha1"]) * x4 ** (1.0 + k["alpha5"])
    return lam, f, g, h


def _V_grid(gamma, j, n=4000):
    """V from (just above) V0 to V2, clustered towards V0 where lambda -> 0."""
    k = _coefficients(gamma, j)
    V0, V2 = k["V0"], k["V2"]
    s = np.linspace(0.0, 1.0, n)
    # lambda ~ (V - V0)^(-alpha2): a geometric spacing in V - V0 resolves small lambda
    return V0 + (V2 - V0) * 10.0 ** (-12.0 * (1.0 - s))


def reduced_profile(gamma=5.0 / 3.0, dimension=3, n=4000):
    """Tabulated self-similar profile: dict of arrays lambda (increasing, to 1),
    f = v/v2, g = rho/rho2, h = p/p2."""
    lam, f, g, h = _profile_of_V(_V_grid(gamma, dimension, n), gamma, dimension)
    ok = np.isfinite(lam) & np.isfinite(g) & np.isfinite(h) & np.isfinite(f)
    lam, f, g, h = lam[ok], f[ok], g[ok], h[ok]
    order = np.argsort(lam)
    return dict(lam=lam[order], f=f[order], g=g[order], h=h[order])


def energy_integral(gamma=5.0 / 3.0, dimension=3, n=40000):
    """K with E = K rho1 R^(j+2) / t^2 (so xi0 = K^(-1/(j+2)))."""
    j = dimension
    p = reduced_profile(gamma, j, n)
    b = (gamma + 1) / (gamma - 1)
    integrand = (0.5 * b * (2.0 / (gamma + 1)) ** 2 * p["g"] * p["f"] ** 2
                 + 2.0 * p["h"] / ((gamma + 1) * (gamma - 1))) * p["lam"] ** (j - 1)
    lam = np.concatenate([[0.0], p["lam"]])
    integrand = np.concatenate([[0.0], integrand])
    integral = np.trapezoid(integrand, lam) if hasattr(np, "trapezoid") else np.trapz(integrand, lam)
    return _SIGMA[j] * 4.0 / (j + 2) ** 2 * integral


@functools.lru_cache(maxsize=None)
def xi0(gamma=5.0 / 3.0, dimension=3):
    """The dimensionless constant of R(t) = xi0 (E t^2/rho1)^(1/(D+2))."""
    return energy_integral(gamma, dimension) ** (-1.0 / (dimension + 2))


def shock_radius(t, E=1.0, rho1=1.0, gamma=5.0 / 3.0, dimension=3):
    """R(t) = xi0 (E t^2 / rho1)^(1/(D+2))."""
    return xi0(gamma, dimension) * (E * np.asarray(t, dtype=float) ** 2 / rho1) ** (1.0 / (dimension + 2))


def shock_time(R, E=1.0, rho1=1.0, gamma=5.0 / 3.0, dimension=3):
    """The time at which the shock reaches radius R."""
    return np.sqrt(rho1 / E * (R / xi0(gamma, dimension)) ** (dimension + 2))


def profile(r, t, E=1.0, rho1=1.0, gamma=5.0 / 3.0, dimension=3):
    """Exact density, radial velocity and pressure at radii r and time t.

    Returns dict rho, v, p (arrays like r) and R (shock radius).  Outside the
    shock: rho1, 0, 0 (the cold-gas limit).
    """
    j = dimension
    R = float(shock_radius(t, E, rho1, gamma, j))
    U = 2.0 * R / ((j + 2) * t)
    rho2 = (gamma + 1) / (gamma - 1) * rho1
    v2 = 2.0 * U / (gamma + 1)
    p2 = 2.0 * rho1 * U**2 / (gamma + 1)
    tab = reduced_profile(gamma, j)
    lam = np.asarray(r, dtype=float) / R
    inside = lam < 1.0
    li = np.clip(lam, tab["lam"][0], 1.0)
    rho = np.where(inside, rho2 * np.interp(li, tab["lam"], tab["g"]), rho1)
    v = np.where(inside, v2 * np.interp(li, tab["lam"], tab["f"]), 0.0)
    p = np.where(inside, p2 * np.interp(li, tab["lam"], tab["h"]), 0.0)
    return dict(rho=rho, v=v, p=p, R=R)


# ---------------------------------------------------------------------------
# Independent check: the Sedov ODEs integrated inwards from the shock
# ---------------------------------------------------------------------------


def ode_profile(gamma=5.0 / 3.0, dimension=3, lam_min=1e-4):
    """Integrate the similarity ODEs from the shock (lambda = 1) to lam_min.

    Variables (xi = ln lambda, delta = 2/(j+2)): v = (delta r/t) V,
    rho = rho1 G, p = rho1 (delta r/t)^2 P.  Mass, momentum and entropy give,
    with ' = d/dxi,
        (V - 1) G'/G + V' + j V = 0
        (V - 1) V' + P'/G = -(delta-1)/delta V - (V - 1) V - 2 P/G
        (V - 1) (P'/P - gamma G'/G) = -2 (delta-1)/delta - 2 (V - 1)
    and the strong-shock values V = 2/(gamma+1), G = (gamma+1)/(gamma-1),
    P = 2/(gamma+1) at xi = 0.  Returns dict lam, V, G, P (lambda increasing).
    """
    from scipy.integrate import solve_ivp

    j, g = dimension, float(gamma)
    delta = 2.0 / (j + 2)
    k = (delta - 1.0) / delta

    def rhs(_xi, y):
        V, lnG, lnP = y
        G, P = np.exp(lnG), np.exp(lnP)
        w = V - 1.0
        # unknowns a = V', b = lnG', c = lnP'
        A = np.array([[1.0, w, 0.0],
                      [w, 0.0, P / G],
                      [0.0, -g * w, w]])
        rhs_ = np.array([-j * V, -k * V - w * V - 2.0 * P / G, -2.0 * k - 2.0 * w])
        return np.linalg.solve(A, rhs_)

    def empty(_xi, y):    # the centre is evacuated: stop where rho/rho1 < 1e-12
        return y[1] - np.log(1e-12)

    empty.terminal = True
    y0 = [2.0 / (g + 1), np.log((g + 1) / (g - 1)), np.log(2.0 / (g + 1))]
    sol = solve_ivp(rhs, (0.0, np.log(lam_min)), y0, method="LSODA", rtol=1e-10, atol=1e-12,
                    dense_output=True, events=empty)
    xi = np.linspace(sol.t[-1], 0.0, 20000)
    V, lnG, lnP = sol.sol(xi)
    return dict(lam=np.exp(xi), V=V, G=np.exp(lnG), P=np.exp(lnP))


def xi0_ode(gamma=5.0 / 3.0, dimension=3):
    """xi0 from :func:`ode_profile` and E = sigma_j delta^2 rho1 R^(j+2)/t^2
    Int (G V^2/2 + P/(gamma-1)) lambda^(j+1) dlambda."""
    j = dimension
    p = ode_profile(gamma, j)
    delta = 2.0 / (j + 2)
    integrand = (0.5 * p["G"] * p["V"] ** 2 + p["P"] / (gamma - 1)) * p["lam"] ** (j + 1)
    trap = np.trapezoid if hasattr(np, "trapezoid") else np.trapz
    K = _SIGMA[j] * delta**2 * trap(integrand, p["lam"])
    return K ** (-1.0 / (j + 2))
