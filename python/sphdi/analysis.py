"""Analysis tools for the SPH-DI test problems (pure numpy).

Contents
--------
* Exact Riemann solver for an ideal gas (Toro 2009, *Riemann Solvers and
  Numerical Methods for Fluid Dynamics*, 3rd ed., chapter 4) and its use for
  the mirrored Sod tube built by :func:`sphdi.scenes.sod`.
* Error norms: :func:`l1_error`, :func:`contact_blip`, :func:`observed_order`.
* Kelvin-Helmholtz mode amplitude (McNally, Lyra & Passy 2012, ApJS 201, 18,
  definition quoted in their reference table) and the KH growth time.
* Hydrostatic-square shape metrics (the hydrostatic test of Saitoh & Makino 2013).
* Zel'dovich pancake: errors against the exact solution before the caustic
  (:func:`zeldovich_errors`), shock and central entropy after it (:func:`pancake_shock`).
* :class:`Snapshot` / :func:`snapshot`: the particles at one time by name, made
  from a dump (:func:`sphdi.lammps_data.read_dump`), a run's snapshot, a
  :class:`sphdi.scenes.Scene` or a user's own arrays; the metrics of
  :mod:`sphdi.validate` and the figures of :mod:`sphdi.plots` read them.

Conventions
-----------
* Velocities are called ``u`` in the 1-D Riemann problem (Toro's notation);
  the specific internal energy of the exact solution is ``e = p/((gamma-1) rho)``.
* Positions are plain numpy arrays; periodic boxes are ``(Lx, Ly)`` lengths with
  the lower corner at the origin unless stated otherwise.
"""

from dataclasses import dataclass

import numpy as np

# ---------------------------------------------------------------------------
# Snapshots
# ---------------------------------------------------------------------------


@dataclass
class Snapshot:
    """The particles at one time, by name.

    Attributes
    ----------
    x, v : (N, 3) positions and velocities (z = 0 in 2-D).
    rho : (N,) mass density.
    u : (N,) specific internal energy (None if unknown).
    P : (N,) pressure (None if unknown).
    type : (N,) particle type (ones if unknown).
    mass : (N,) particle mass (None if unknown).
    time : the simulated time (None if unknown).
    box : ((xlo, xhi), (ylo, yhi), (zlo, zhi)) or None.
    """

    x: np.ndarray
    v: np.ndarray
    rho: np.ndarray
    u: np.ndarray
    P: np.ndarray
    type: np.ndarray
    mass: np.ndarray = None
    time: float = None
    box: tuple = None

    @property
    def n(self):
        return len(self.rho)

    def require(self, *names):
        """ValueError naming the quantities among ``names`` the snapshot lacks."""
        missing = [name for name in names if getattr(self, name) is None]
        if missing:
            hint = {"P": "P, or u (or c_e) with scene= or gamma=", "mass": "mass, or scene=",
                    "u": "u, or c_e with scene= or mass=", "time": "time, or t="}
            raise ValueError("the snapshot has no " + "; no ".join(hint.get(m, m) for m in missing))
        return self


def _vectors(data, name, components):
    """(N, 3) array of ``data[name]`` (N, 3) or of its components (x, y, z / vx, vy, vz)."""
    if name in data and np.ndim(data[name]) == 2:
        out = np.zeros((len(data[name]), 3))
        value = np.asarray(data[name], dtype=float)
        out[:, :value.shape[1]] = value
        return out
    first = np.asarray(data[components[0]], dtype=float)
    return np.column_stack([np.asarray(data[c], dtype=float) if c in data else np.zeros_like(first)
                            for c in components])


def snapshot(data, scene=None, gamma=None, mass=None):
    """The :class:`Snapshot` of ``data``, which is one of

    * a :class:`Snapshot` (returned as it is);
    * a dict of arrays: a snapshot of :func:`sphdi.run.run` or
      :func:`sphdi.lammps_data.read_dump` (x, y, z, vx, vy, vz, type, c_rho and
      c_e = m u), or a user's own arrays with the names x (N, 3) or x, y, z;
      v (N, 3) or vx, vy, vz; rho (or c_rho); u (or c_e, the energy m u of a
      particle); P (or p, pressure); type; mass; time; box;
    * an object with those attributes (e.g. a :class:`sphdi.scenes.Scene`, the
      initial state).

    Missing quantities come from ``scene`` (mass and gamma per type) or from
    ``mass`` / ``gamma``; P = (gamma_t - 1) rho u wherever gamma and u are
    known (the pressure at the snapshot's time), else the data's own P.  What cannot be had is None (:meth:`Snapshot.require` names it)."""
    if isinstance(data, Snapshot):
        return data
    if not isinstance(data, dict):
        if scene is None and hasattr(data, "gamma_of_type"):
            scene = data      # a Scene: its own gamma per type
        data = {k: getattr(data, k) for k in ("x", "v", "rho", "u", "P", "type", "mass", "time", "box")
                if getattr(data, k, None) is not None and not callable(getattr(data, k))}
    x = _vectors(data, "x", ("x", "y", "z"))
    n = len(x)
    v = _vectors(data, "v", ("vx", "vy", "vz")) if ("v" in data or "vx" in data) else np.zeros((n, 3))
    ptype = np.asarray(data.get("type", np.ones(n)), dtype=int)
    rho = data.get("rho", data.get("c_rho"))
    if rho is None:
        raise ValueError("the snapshot has no density (rho or c_rho)")
    rho = np.asarray(rho, dtype=float)
    m = data.get("mass", mass)
    if m is None and scene is not None:
        by_type = {int(t): scene.mass[scene.type == t][0] for t in np.unique(scene.type)}
        m = np.array([by_type[int(t)] for t in ptype])
    m = None if m is None else np.broadcast_to(np.asarray(m, dtype=float), (n,))
    u = data.get("u")
    if u is None and "c_e" in data and m is not None:   # c_e is the energy m u of a particle
        u = np.asarray(data["c_e"], dtype=float) / m
    u = None if u is None else np.asarray(u, dtype=float)
    # the pressure at the snapshot's time, (gamma_t - 1) rho u, where the gamma is
    # known: a dump's P column is the scheme's pressure of the last force
    # evaluation, whose u is half a step older (the published tables use this one)
    p = None
    if u is not None and (scene is not None or gamma is not None):
        g = (np.array([scene.gamma_of_type(t) for t in range(ptype.max() + 1)])[ptype]
             if scene is not None else np.asarray(gamma, dtype=float))
        p = (g - 1.0) * rho * u
    if p is None:
        p = next((data[k] for k in ("P", "p", "pressure") if k in data and not callable(data[k])), None)
    box = data.get("box")
    if box is None and scene is not None:
        box = scene.box
    return Snapshot(x, v, rho, u, None if p is None else np.asarray(p, dtype=float), ptype, m, data.get("time"),
                    None if box is None else tuple(tuple(float(b) for b in row[:2]) for row in box))


# ---------------------------------------------------------------------------
# Exact Riemann solver (Toro 2009, chapter 4)
# ---------------------------------------------------------------------------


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


# ---------------------------------------------------------------------------
# Error norms
# ---------------------------------------------------------------------------


def l1_error(x, values, x_exact, exact_values, window=None):
    """Mean absolute deviation of particle values from an exact profile.

    L1 = (1/N_w) sum_{i in window} |values_i - exact(x_i)|, where exact(x) is the
    linear interpolation of (x_exact, exact_values) and the window is
    a <= x_i <= b (all particles if ``window`` is None).
    """
    x = np.asarray(x, dtype=float)
    values = np.asarray(values, dtype=float)
    order = np.argsort(x_exact)
    xe = np.asarray(x_exact, dtype=float)[order]
    ve = np.asarray(exact_values, dtype=float)[order]
    mask = np.ones(x.shape, dtype=bool) if window is None else (x >= window[0]) & (x <= window[1])
    if not mask.any():
        raise ValueError("no particles inside the window")
    return float(np.mean(np.abs(values[mask] - np.interp(x[mask], xe, ve))))


def contact_blip(x, p, t, riemann_solution_or_params, halfwidth):
    """Pressure blip at the contact discontinuity: max |P_i - P*| / P*.

    Taken over the particles with |x_i - x_c| <= halfwidth, x_c = x0 + u* t the
    exact contact position at time t.  ``riemann_solution_or_params`` is either
    a dict returned by :func:`exact_riemann` / :func:`sod_tube_exact` (its
    ``x0``, ``u_star`` and ``p_star`` are used) or a dict of the keyword
    arguments of :func:`exact_riemann` without x and t (rho_l, p_l, u_l, rho_r,
    p_r, u_r, gamma and optionally x0).  Only the contact at x_c is examined:
    for the mirrored Sod tube pass |x| to include both contacts.
    """
    info = riemann_solution_or_params
    if "p_star" not in info:
        info = exact_riemann(x=np.empty(0), t=t, **info)
    x_c = info["x0"] + info["u_star"] * t
    x = np.asarray(x, dtype=float)
    p = np.asarray(p, dtype=float)
    near = np.abs(x - x_c) <= halfwidth
    if not near.any():
        raise ValueError("no particles within halfwidth of the contact")
    return float(np.max(np.abs(p[near] - info["p_star"])) / info["p_star"])


def observed_order(resolutions, errors):
    """Observed convergence order: minus the least-squares slope of log(error)
    against log(resolution), resolution = particles per unit length.  Positive
    for errors that decrease with resolution (error ~ resolution^-order)."""
    slope = np.polyfit(np.log(np.asarray(resolutions, dtype=float)),
                       np.log(np.asarray(errors, dtype=float)), 1)[0]
    return float(-slope)


# ---------------------------------------------------------------------------
# Kelvin-Helmholtz
# ---------------------------------------------------------------------------


def _projected_amplitude(vy, volume, phase, weight):
    """M = 2 sqrt[(sum s_i/sum d_i)^2 + (sum c_i/sum d_i)^2] with
    s_i = vy_i w_i sin(phase_i) e_i, c_i = vy_i w_i cos(phase_i) e_i, d_i = w_i e_i
    (McNally, Lyra & Passy 2012)."""
    we = np.broadcast_to(np.asarray(volume, dtype=float), np.shape(vy)) * weight
    d = np.sum(we)
    s = np.sum(vy * we * np.sin(phase))
    c = np.sum(vy * we * np.cos(phase))
    return float(2.0 * np.hypot(s / d, c / d))


def kh_mode_amplitude_mcnally(x, y, vy, volume, box=(1.0, 1.0)):
    """KH mode amplitude exactly as defined by McNally, Lyra & Passy (2012)
    (quoted in the header of ``reference/mcnally2012_kh_mode_amplitude.txt``).

        M = 2 sqrt[(sum s_i / sum d_i)^2 + (sum c_i / sum d_i)^2]
        s_i = vy_i w_i sin(4 pi x_i) e_i,  c_i = vy_i w_i cos(4 pi x_i) e_i,  d_i = w_i e_i
        e_i = exp(-4 pi |y_i - 0.25|)        for y_i < 0.5
              exp(-4 pi |(1 - y_i) - 0.25|)  otherwise

    w_i = particle volume m_i/rho_i.  The formula is for the unit periodic box;
    positions are wrapped into ``box`` = (Lx, Ly) (lower corner at the origin)
    and scaled to unit length, so for the unit box they are used as given.
    """
    xs = np.mod(np.asarray(x, dtype=float), box[0]) / box[0]
    ys = np.mod(np.asarray(y, dtype=float), box[1]) / box[1]
    e = np.where(ys < 0.5, np.exp(-4.0 * np.pi * np.abs(ys - 0.25)),
                 np.exp(-4.0 * np.pi * np.abs((1.0 - ys) - 0.25)))
    return _projected_amplitude(np.asarray(vy, dtype=float), volume, 4.0 * np.pi * xs, e)


def kh_mode_amplitude(x, y, vy, volume, wavelength, y_interfaces, box=(1.0, 1.0)):
    """KH mode amplitude for a general shear-layer setup (generalises McNally et al. 2012).

    Same projection as :func:`kh_mode_amplitude_mcnally` with mode number
    k = 2 pi / wavelength (phase k x_i) and weight e_i = exp(-k d_i), d_i the
    periodic (minimum-image, period box[1]) distance in y to the nearest
    interface in ``y_interfaces``.  For wavelength 0.5 and interfaces 0.25,
    0.75 in the unit box this equals the McNally definition.
    """
    k = 2.0 * np.pi / wavelength
    y = np.asarray(y, dtype=float)
    dist = np.full(y.shape, np.inf)
    for y_int in np.atleast_1d(y_interfaces):
        dy = y - y_int
        dy -= box[1] * np.round(dy / box[1])
        dist = np.minimum(dist, np.abs(dy))
    return _projected_amplitude(np.asarray(vy, dtype=float), volume, k * np.asarray(x, dtype=float),
                                np.exp(-k * dist))


def load_mcnally_reference(path):
    """Read the McNally et al. (2012) reference table: returns (t, M) arrays.
    Lines starting with '#' are comments; two columns t and M."""
    data = np.loadtxt(path, comments="#", ndmin=2)
    return data[:, 0], data[:, 1]


def mcnally_deviation(t, M, t_ref, M_ref, tmin=0.5, tmax=1.5):
    """Max relative deviation max |M(t_ref)/M_ref - 1| over reference times in [tmin, tmax].

    The run's amplitude (t, M) is linearly interpolated onto the reference times;
    the run must cover the window (ValueError otherwise).
    """
    t = np.asarray(t, dtype=float)
    M = np.asarray(M, dtype=float)
    t_ref = np.asarray(t_ref, dtype=float)
    M_ref = np.asarray(M_ref, dtype=float)
    sel = (t_ref >= tmin) & (t_ref <= tmax)
    if not sel.any():
        raise ValueError("no reference times inside the window")
    order = np.argsort(t)
    t, M = t[order], M[order]
    if t[0] > t_ref[sel].min() or t[-1] < t_ref[sel].max():
        raise ValueError("the run does not cover the comparison window")
    return float(np.max(np.abs(np.interp(t_ref[sel], t, M) / M_ref[sel] - 1.0)))


def kh_timescale(rho1, rho2, wavelength, dv):
    """Kelvin-Helmholtz growth time tau_KH = (rho1 + rho2) lambda / (sqrt(rho1 rho2) dv),
    dv the velocity difference across the shear layer (Price 2008, JCP 227, 10040;
    used in the same form by Saitoh & Makino 2013)."""
    return (rho1 + rho2) * wavelength / (np.sqrt(rho1 * rho2) * dv)


# ---------------------------------------------------------------------------
# Hydrostatic square
# ---------------------------------------------------------------------------


def square_metrics(x0, y0, x, y, inner0_mask, p, v, side=0.5, center=(0.5, 0.5), corner=0.05,
                   box=(1.0, 1.0), p_true=2.5):
    """Shape and equilibrium metrics of the hydrostatic-square test (2-D, x-y plane).

    Inside means |dx| < side/2 and |dy| < side/2 with (dx, dy) the periodic
    minimum-image offset from ``center`` in the box (Lx, Ly).

    Returns dict with
        ``inside_fraction`` : fraction of initially inner particles (inner0_mask)
            now inside the original square;
        ``corner_retention`` : of the inner particles that started in one of the
            four corner x corner boxes at the square's corners (inside the
            square), the fraction now inside the same corner box;
        ``outer_intruders`` : number of initially outer particles now inside;
        ``v_rms`` : sqrt(mean |v|^2) over all particles (v of shape (N, dim));
        ``p_l1`` : mean |P_i - p_true|.
    """
    half = 0.5 * side
    inner0 = np.asarray(inner0_mask, dtype=bool)

    def offsets(px, py):
        dx = np.asarray(px, dtype=float) - center[0]
        dy = np.asarray(py, dtype=float) - center[1]
        dx -= box[0] * np.round(dx / box[0])
        dy -= box[1] * np.round(dy / box[1])
        return dx, dy

    def corner_index(dx, dy):
        """Index 0..3 of the corner box containing the point, -1 if none."""
        in_x = (np.abs(dx) < half) & (np.abs(dx) > half - corner)
        in_y = (np.abs(dy) < half) & (np.abs(dy) > half - corner)
        idx = 2 * (dx > 0) + (dy > 0)
        return np.where(in_x & in_y, idx, -1)

    dx0, dy0 = offsets(x0, y0)
    dx, dy = offsets(x, y)
    inside = (np.abs(dx) < half) & (np.abs(dy) < half)
    start_corner = np.where(inner0, corner_index(dx0, dy0), -1)
    in_corner = start_corner >= 0
    if not in_corner.any():
        raise ValueError("no inner particle starts inside a corner box")
    v = np.asarray(v, dtype=float)
    return {
        "inside_fraction": float(np.mean(inside[inner0])),
        "corner_retention": float(np.mean(corner_index(dx, dy)[in_corner] == start_corner[in_corner])),
        "outer_intruders": int(np.count_nonzero(inside & ~inner0)),
        "v_rms": float(np.sqrt(np.mean(np.sum(v * v, axis=1)))),
        "p_l1": float(np.mean(np.abs(np.asarray(p, dtype=float) - p_true))),
    }


# ---------------------------------------------------------------------------
# Zel'dovich pancake
# ---------------------------------------------------------------------------


def zeldovich_errors(x, v, rho, temperature, exact, box):
    """Errors of a pancake snapshot against the exact solution before the caustic.

    ``x``, ``v`` (positions and peculiar velocities along the wave), ``rho`` and
    ``temperature`` per particle; ``exact`` a dict of the same names at each
    particle's Lagrangian coordinate (x unwrapped is fine), ``v_amplitude`` and
    ``expanding``, the particles whose neighborhood still expands physically along
    the wave (no artificial viscosity acts there).  Returns the largest position
    error (periodic, length units), the L1 and largest relative errors of density
    and temperature, the L1 and largest velocity errors over the amplitude, and
    the L1 density and temperature errors of the expanding part (``_expanding``)."""
    dx = np.mod(np.asarray(x) - exact["x"] + 0.5 * box, box) - 0.5 * box
    drho = np.abs(np.asarray(rho) / exact["rho"] - 1.0)
    dT = np.abs(np.asarray(temperature) / exact["temperature"] - 1.0)
    dv = np.abs(np.asarray(v) - exact["v"]) / exact["v_amplitude"]
    out = exact["expanding"]
    return {"x_max": float(np.max(np.abs(dx))), "rho_l1": float(np.mean(drho)), "rho_max": float(np.max(drho)),
            "T_l1": float(np.mean(dT)), "T_max": float(np.max(dT)),
            "v_l1": float(np.mean(dv)), "v_max": float(np.max(dv)),
            "rho_l1_expanding": float(np.mean(drho[out])), "T_l1_expanding": float(np.mean(dT[out])),
            "expanding_fraction": float(np.mean(out))}


def pancake_shock(x, temperature, entropy, temperature_cold, entropy_initial, centre, box,
                  central_fraction=1.0 / 32.0):
    """Shock and central entropy of a pancake after the caustic.

    Per particle: ``temperature`` and the entropy function A = P/rho^gamma
    (``entropy``); ``temperature_cold`` is that of the unshocked gas at the mean
    density (the adiabat of the initial state), ``entropy_initial`` the uniform A
    of the initial state.  A particle counts as shocked when log T lies above the
    middle between log temperature_cold and the log T of the centre (the shock
    heats by many orders of magnitude; T rather than A because the DISPH density
    of a cold particle next to hot ones, hence its A, can be far off).  Returns:
    ``x_shock``, the distance |x - centre| that encloses as many particles as are
    shocked (midway between that particle and the next: robust against the few
    particles that stream through the pancake's centre); ``shocked_fraction``,
    the fraction of the mass that went through the shock;
    ``central_entropy``, the median A / A_0 of the ``central_fraction`` of the
    particles nearest the centre (a fixed mass, the same at every resolution);
    ``central_temperature``, their median T."""
    r = np.abs(np.mod(np.asarray(x) - centre + 0.5 * box, box) - 0.5 * box)
    inner = np.argsort(r)[:max(1, int(round(central_fraction * len(r))))]
    t_centre = float(np.median(np.asarray(temperature)[inner]))
    shocked = np.log(temperature) > 0.5 * (np.log(temperature_cold) + np.log(max(t_centre, temperature_cold)))
    n_shocked = int(shocked.sum())
    r_sorted = np.concatenate([[0.0], np.sort(r), [0.5 * box]])
    return {"x_shock": float(0.5 * (r_sorted[n_shocked] + r_sorted[n_shocked + 1])),
            "shocked_fraction": float(np.mean(shocked)),
            "central_entropy": float(np.median(np.asarray(entropy)[inner])) / entropy_initial,
            "central_temperature": t_centre}


def layzer_irvine(a, kinetic, comoving_thermal, comoving_potential, gamma, pair_virial=None):
    """The cosmic energy (Layzer-Irvine) equation of a comoving run, from the energies
    after each step: a the scale factor, ``kinetic`` K = sum m v^2 / 2 with the
    peculiar velocities, ``comoving_thermal`` sum m u_c (esph of fix disph/cosmo,
    u_c = a^(3(gamma-1)) u), ``comoving_potential`` W_c, the gravitational energy
    that grav/long + PPPM report from the comoving positions.  With U =
    a^(-3(gamma-1)) sum m u_c and the peculiar potential energy W = (W_c - W_c,i) / a,

        d(K + U + W)/dt + H (2K + W + 3(gamma-1) U + V_visc) = 0

    (doc/cosmology.md).  A constant added to W_c drops out of the equation (its
    C/a obeys d(C/a)/dt = -H C/a); W is measured from the initial W_c,i, the
    energy of the particle lattice (positive: a lattice is anti-clustered against
    the uniform background), which would otherwise dominate W at early times.
    V_visc >= 0 is the virial of the viscous forces (the viscosity acts on the
    physical velocity, Hubble flow included): from ``pair_virial``, sum x.f of pair
    disph as LAMMPS tallies it (comoving, each part scaled by fix disph/cosmo's
    factor), minus its pressure part, which for the SPH pressure forces is
    3(gamma-1) sum m u_c times the pressure factor a^(1-3(gamma-1)), divided by the
    viscous factor a.  Without ``pair_virial`` V_visc is left out.  The H term is
    integrated over ln a, H dt = d ln a, with the trapezoid rule over the steps.
    Returns the arrays K, U, W, V_visc, the integral, the residual Delta(K + U + W)
    + integral, W_lattice = W_c,i, ``violation`` |residual| / |W| at the end,
    ``max_violation`` the largest |residual| over the run divided by the final |W|,
    and ``violation_without_viscosity`` the final one without V_visc."""
    a = np.asarray(a, float)
    eps = 3.0 * (gamma - 1.0)
    K = np.asarray(kinetic, float)
    E_c = np.asarray(comoving_thermal, float)
    U = E_c * a ** -eps
    W_c = np.asarray(comoving_potential, float)
    W = (W_c - W_c[0]) / a
    V_visc = np.zeros_like(a) if pair_virial is None else (np.asarray(pair_virial, float) - eps * E_c * a ** (1.0 - eps)) / a

    def integral_of(source):
        return np.concatenate([[0.0], np.cumsum(0.5 * (source[1:] + source[:-1]) * np.diff(np.log(a)))])

    energy = K + U + W
    integral = integral_of(2.0 * K + W + eps * U + V_visc)
    residual = energy - energy[0] + integral
    without = energy - energy[0] + integral_of(2.0 * K + W + eps * U)
    return dict(a=a, K=K, U=U, W=W, V_visc=V_visc, integral=integral, residual=residual, W_lattice=float(W_c[0]),
                violation=float(abs(residual[-1]) / abs(W[-1])),
                max_violation=float(np.max(np.abs(residual)) / abs(W[-1])),
                violation_without_viscosity=float(abs(without[-1]) / abs(W[-1])))


def clustering(snap, n_grid, overdensity=10.0):
    """Clustering of a cosmological :class:`sphdi.snapshots.Snapshot`: the variance of
    the CIC density contrast of the dark matter and of the gas on an n_grid^3 mesh,
    the median gas temperature (K), the slope of log T against log rho of the gas
    (nan while the densities are uniform) and the mean temperature of the gas
    above ``overdensity`` times its mean density over that of the gas below the
    mean (means, not medians: DISPH gives cold particles next to hot ones too high
    a density, see doc/cosmology.md)."""
    from . import cosmo_scenes, units

    box = float(snap.box[0])
    gas, dm = snap.particles[0], snap.particles[1]
    temperature = units.temperature_from_internal_energy(gas["InternalEnergies"], snap.mu, snap.gamma)
    rho = gas["Densities"] / (gas["Masses"].sum() / box ** 3)
    result = {f"{name}_variance": float(np.var(cosmo_scenes.cic_density(p["Coordinates"], box, n_grid)))
              for name, p in (("dm", dm), ("gas", gas))}
    result["median_temperature"] = float(np.median(temperature))
    log_rho = np.log10(rho)
    result["temperature_density_slope"] = (float(np.polyfit(log_rho, np.log10(temperature), 1)[0])
                                           if np.std(log_rho) > 1e-6 else float("nan"))
    dense, thin = rho > overdensity, rho < 1.0
    result["dense_over_thin_temperature"] = (float(np.mean(temperature[dense]) / np.mean(temperature[thin]))
                                             if dense.any() and thin.any() else float("nan"))
    result["dense_fraction"] = float(dense.mean())
    return result
