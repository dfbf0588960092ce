"""The exact Riemann problem of an ideal gas (Toro 2009, *Riemann Solvers and
Numerical Methods for Fluid Dynamics*, 3rd ed., chapter 4) and its use for the
mirrored Sod tube built by :func:`sphdi.scenes.sod`.

Velocities are called ``u`` (Toro's notation); the specific internal energy of
the solution is ``e = p/((gamma-1) rho)``.
"""
import numpy as np


def _pressure_function(p, rho_k, p_k, a_k, gamma):
    """Toro eqs. (4.6)-(4.7): f_K(p) and its derivative for one side K.

    Shock branch (p > p_K), Toro (4.6)/(4.37):
        f = (p - p_K) sqrt(A_K / (p + B_K)),  A_K = 2/((g+1) rho_K),  B_K = (g-1)/(g+1) p_K
    Rarefaction branch (p <= p_K), Toro (4.7)/(4.37):
        f = 2 a_K/(g-1) [(p/p_K)^((g-1)/(2g)) - 1]
    """
    g = gamma
    if p > p_k:
        a_coef = 2.0 / ((g + 1.0) * rho_k)
        b_coef = (g - 1.0) / (g + 1.0) * p_k
        root = np.sqrt(a_coef / (p + b_coef))
        f = (p - p_k) * root
        df = root * (1.0 - 0.5 * (p - p_k) / (b_coef + p))
    else:
        ratio = p / p_k
        f = 2.0 * a_k / (g - 1.0) * (ratio ** ((g - 1.0) / (2.0 * g)) - 1.0)
        df = ratio ** (-(g + 1.0) / (2.0 * g)) / (rho_k * a_k)
    return f, df


def _star_state(rho_l, p_l, u_l, rho_r, p_r, u_r, gamma, tol=1e-12, max_iter=200):
    """Star-region pressure and velocity by Newton iteration (Toro section 4.3).

    Initial guess: two-rarefaction approximation (Toro eq. 4.46), which is
    positive whenever no vacuum forms.  f(p) = f_L + f_R + (u_R - u_L) is
    monotone increasing and concave, so after at most one step the iteration
    approaches the root from below; negative iterates are clipped to a tiny
    positive floor as in Toro's routine STARPU.
    """
    g = gamma
    a_l = np.sqrt(g * p_l / rho_l)
    a_r = np.sqrt(g * p_r / rho_r)
    du = u_r - u_l
    # Pressure positivity condition, Toro eq. (4.40).
    if 2.0 * (a_l + a_r) / (g - 1.0) <= du:
        raise ValueError("initial states generate a vacuum (Toro eq. 4.40 violated)")
    z = (g - 1.0) / (2.0 * g)
    p = ((a_l + a_r - 0.5 * (g - 1.0) * du) / (a_l / p_l**z + a_r / p_r**z)) ** (1.0 / z)
    floor = 1e-14 * max(p_l, p_r)
    for _ in range(max_iter):
        f_l, df_l = _pressure_function(p, rho_l, p_l, a_l, g)
        f_r, df_r = _pressure_function(p, rho_r, p_r, a_r, g)
        p_new = max(p - (f_l + f_r + du) / (df_l + df_r), floor)
        change = 2.0 * abs(p_new - p) / (p_new + p)
        p = p_new
        if change < tol:
            break
    else:
        raise RuntimeError("Newton iteration for the star pressure did not converge")
    f_l, _ = _pressure_function(p, rho_l, p_l, a_l, g)
    f_r, _ = _pressure_function(p, rho_r, p_r, a_r, g)
    u = 0.5 * (u_l + u_r) + 0.5 * (f_r - f_l)  # Toro eq. (4.9)
    return p, u, a_l, a_r


def exact_riemann(rho_l, p_l, u_l, rho_r, p_r, u_r, gamma, x, t, x0=0.0):
    """Exact solution of the 1-D Riemann problem for an ideal gas (Toro chapter 4).

    Left state (rho_l, p_l, u_l) for x < x0 and right state for x > x0 at t = 0;
    any ratio of specific heats gamma > 1.  All four wave patterns are handled
    (shock or rarefaction on each side, Toro section 4.5 sampling).

    Parameters
    ----------
    x : array_like
        Positions at which the solution is sampled.
    t : float
        Time (>= 0).  At t = 0 the initial discontinuity is returned.

    Returns
    -------
    dict with
        ``rho``, ``p``, ``u``, ``e`` : arrays at x (e = p/((gamma-1) rho), the
        specific internal energy);
        ``p_star``, ``u_star``, ``rho_star_l``, ``rho_star_r`` : star region;
        ``left_wave``, ``right_wave`` : ``'shock'`` or ``'rarefaction'``;
        ``x_contact`` : contact position x0 + u_star t;
        ``x_shock_l``, ``x_shock_r`` : shock positions (NaN for a rarefaction);
        ``x_head_l``, ``x_tail_l``, ``x_head_r``, ``x_tail_r`` : rarefaction
        head/tail positions (NaN for a shock);
        ``x0``, ``t``, ``gamma`` : the inputs.

    Raises
    ------
    ValueError if the states generate a vacuum (Toro eq. 4.40) or t < 0.
    """
    if t < 0:
        raise ValueError("t must be non-negative")
    g = float(gamma)
    p_star, u_star, a_l, a_r = _star_state(rho_l, p_l, u_l, rho_r, p_r, u_r, g)
    gm, gp = (g - 1.0) / (g + 1.0), (g + 1.0) / (2.0 * g)
    sol = {"p_star": p_star, "u_star": u_star, "x0": x0, "t": t, "gamma": g}
    nan = float("nan")

    # Left wave (Toro 4.5.1 / 4.5.2).
    if p_star > p_l:
        ratio = p_star / p_l
        rho_star_l = rho_l * (ratio + gm) / (gm * ratio + 1.0)  # Toro eq. (4.50)
        s_shock_l = u_l - a_l * np.sqrt(gp * ratio + (g - 1.0) / (2.0 * g))  # eq. (4.52)
        sol.update(left_wave="shock", x_shock_l=x0 + s_shock_l * t, x_head_l=nan, x_tail_l=nan)
    else:
        rho_star_l = rho_l * (p_star / p_l) ** (1.0 / g)  # Toro eq. (4.53)
        a_star_l = a_l * (p_star / p_l) ** ((g - 1.0) / (2.0 * g))  # eq. (4.54)
        s_head_l, s_tail_l = u_l - a_l, u_star - a_star_l  # eq. (4.55)
        sol.update(left_wave="rarefaction", x_shock_l=nan,
                   x_head_l=x0 + s_head_l * t, x_tail_l=x0 + s_tail_l * t)
    # Right wave (Toro 4.5.2).
    if p_star > p_r:
        ratio = p_star / p_r
        rho_star_r = rho_r * (ratio + gm) / (gm * ratio + 1.0)  # Toro eq. (4.57)
        s_shock_r = u_r + a_r * np.sqrt(gp * ratio + (g - 1.0) / (2.0 * g))  # eq. (4.59)
        sol.update(right_wave="shock", x_shock_r=x0 + s_shock_r * t, x_head_r=nan, x_tail_r=nan)
    else:
        rho_star_r = rho_r * (p_star / p_r) ** (1.0 / g)  # Toro eq. (4.60)
        a_star_r = a_r * (p_star / p_r) ** ((g - 1.0) / (2.0 * g))  # eq. (4.61)
        s_head_r, s_tail_r = u_r + a_r, u_star + a_star_r  # eq. (4.62)
        sol.update(right_wave="rarefaction", x_shock_r=nan,
                   x_head_r=x0 + s_head_r * t, x_tail_r=x0 + s_tail_r * t)
    sol.update(rho_star_l=rho_star_l, rho_star_r=rho_star_r, x_contact=x0 + u_star * t)

    x = np.asarray(x, dtype=float)
    rho = np.empty_like(x)
    p = np.empty_like(x)
    u = np.empty_like(x)
    if t == 0:
        left = x < x0
        rho[:], p[:], u[:] = np.where(left, rho_l, rho_r), np.where(left, p_l, p_r), np.where(left, u_l, u_r)
    else:
        s = (x - x0) / t
        left = s <= u_star
        # Left of the contact.
        if sol["left_wave"] == "shock":
            undisturbed = left & (s <= s_shock_l)
            star = left & (s > s_shock_l)
            fan = np.zeros_like(left)
        else:
            undisturbed = left & (s <= s_head_l)
            star = left & (s >= s_tail_l)
            fan = left & ~undisturbed & ~star
        rho[undisturbed], p[undisturbed], u[undisturbed] = rho_l, p_l, u_l
        rho[star], p[star], u[star] = rho_star_l, p_star, u_star
        # Left fan, Toro eq. (4.56).
        c = 2.0 / (g + 1.0) + (g - 1.0) / ((g + 1.0) * a_l) * (u_l - s[fan])
        rho[fan] = rho_l * c ** (2.0 / (g - 1.0))
        u[fan] = 2.0 / (g + 1.0) * (a_l + 0.5 * (g - 1.0) * u_l + s[fan])
        p[fan] = p_l * c ** (2.0 * g / (g - 1.0))
        # Right of the contact.
        right = ~left
        if sol["right_wave"] == "shock":
            undisturbed = right & (s >= s_shock_r)
            star = right & (s < s_shock_r)
            fan = np.zeros_like(right)
        else:
            undisturbed = right & (s >= s_head_r)
            star = right & (s <= s_tail_r)
            fan = right & ~undisturbed & ~star
        rho[undisturbed], p[undisturbed], u[undisturbed] = rho_r, p_r, u_r
        rho[star], p[star], u[star] = rho_star_r, p_star, u_star
        # Right fan, Toro eq. (4.63).
        c = 2.0 / (g + 1.0) - (g - 1.0) / ((g + 1.0) * a_r) * (u_r - s[fan])
        rho[fan] = rho_r * c ** (2.0 / (g - 1.0))
        u[fan] = 2.0 / (g + 1.0) * (-a_r + 0.5 * (g - 1.0) * u_r + s[fan])
        p[fan] = p_r * c ** (2.0 * g / (g - 1.0))
    sol.update(rho=rho, p=p, u=u, e=p / ((g - 1.0) * rho))
    return sol


def sod_tube_exact(x, t, meta):
    """Exact solution for the mirrored periodic shock tube of :func:`sphdi.scenes.sod`.

    The tube is x in [-1, 1) (periodic), dense state for |x| < 0.5, sparse state
    otherwise, so there are two mirror-image Riemann problems at x = +-0.5.  The
    solution for 0 <= x < 1 is the Riemann problem at x0 = +0.5 (dense on the
    left); for -1 <= x < 0 it is the mirror image: rho(x) = rho(-x),
    p(x) = p(-x), u(x) = -u(-x).  This is exact only while the waves of the two
    interfaces have not met, i.e. for t <= ``valid_until`` (returned in the
    dict; ValueError if t exceeds it).

    ``meta`` is ``scene.meta`` of a Sod scene (keys ``left``, ``right`` with
    ``rho``/``p``/``u``, ``gamma``, ``x_interface``, ``domain``).  Returns the
    :func:`exact_riemann` dict for the +0.5 interface, sampled at x.
    """
    lo, hi = meta["domain"]
    length = hi - lo
    x_int = meta["x_interface"]
    left, right = meta["left"], meta["right"]
    g = meta["gamma"]
    xm = lo + np.mod(np.asarray(x, dtype=float) - lo, length)
    sign = np.where(xm < 0.0, -1.0, 1.0)
    sol = exact_riemann(left["rho"], left["p"], left["u"], right["rho"], right["p"], right["u"],
                        g, np.abs(xm), t, x0=x_int)
    # Fastest left-going signal from +x_int must not cross x = 0, fastest
    # right-going signal must not cross x = hi (where the mirror problem's waves arrive).
    a_l = np.sqrt(g * left["p"] / left["rho"])
    a_r = np.sqrt(g * right["p"] / right["rho"])
    ps = sol["p_star"]
    if sol["left_wave"] == "shock":
        s_left = left["u"] - a_l * np.sqrt((g + 1) / (2 * g) * ps / left["p"] + (g - 1) / (2 * g))
    else:
        s_left = left["u"] - a_l
    if sol["right_wave"] == "shock":
        s_right = right["u"] + a_r * np.sqrt((g + 1) / (2 * g) * ps / right["p"] + (g - 1) / (2 * g))
    else:
        s_right = right["u"] + a_r
    t_valid = np.inf
    if s_left < 0:
        t_valid = min(t_valid, x_int / -s_left)
    if s_right > 0:
        t_valid = min(t_valid, (hi - x_int) / s_right)
    sol["valid_until"] = t_valid
    if t > t_valid:
        raise ValueError(f"t = {t} exceeds the validity time {t_valid:.4g} of the mirrored tube")
    sol["u"] = sign * sol["u"]
    return sol
