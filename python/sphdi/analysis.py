"""Analysis tools for the SPH-DI test problems (pure numpy).

Contents
--------
* :func:`exact_riemann`, :func:`sod_tube_exact`: the exact Riemann solution and
  the mirrored Sod tube, from :mod:`sphdi.exact.riemann`.
* Error norms: :func:`l1_error`, :func:`contact_blip`, :func:`observed_order`.
* Kelvin-Helmholtz mode amplitude (McNally, Lyra & Passy 2012, ApJS 201, 18,
  definition quoted in their reference table) and the KH growth time.
* Hydrostatic-square shape metrics (the hydrostatic test of Saitoh & Makino 2013).
* The metrics of the validation tests (:mod:`sphdi.validate`): :func:`sod_metrics`,
  :func:`kh_amplitudes`, :func:`growth_rate`, :func:`square_metrics_nd`, and the
  particle-scale break-up of an interface between particle types
  (:func:`detached_fraction`).
* The metrics of the stability envelope (:mod:`sphdi.extremes`): a kernel mass
  density the same for every scheme, the conditioning 1/(n dV), binned profiles
  and their peak, the energy error of a run, nearest-neighbor distances; a radial
  profile smoothed with the kernel (:func:`smoothed_radial`, the reference of a
  kernel-density shock radius) and the shock radius in mass (:func:`shocked_radius`).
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

from . import sph
from .exact.riemann import exact_riemann, sod_tube_exact  # noqa: F401  (part of this module's interface)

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
    known (the pressure at the snapshot's time), else the data's own P.  What cannot be had is None
    (:meth:`Snapshot.require` names it)."""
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
# Metrics of the validation tests (sphdi.validate): Sod, Kelvin-Helmholtz, square
# ---------------------------------------------------------------------------


def sod_metrics(scene, data, t=None, nngb=None):
    """Errors of one Sod snapshot against the exact solution (whole mirrored tube).

    ``data``: the snapshot, any form :func:`snapshot` reads (a run's snapshot, a
    dump, a user's arrays); ``t``: its time (default: the snapshot's own);
    ``scene``: the Sod scene (its states and particle mass).

    L1(q) = mean over all particles of |q_i - q_exact(x_i)| for q = rho, P, vx
    (:func:`l1_error`); the pressure blip is :func:`contact_blip` over both
    contacts (|x|), within one smoothing length of the low-density side of the
    contact, h_c (from the exact post-shock density rho*_R and NNGB), of the exact
    contact position.
    """
    snap = snapshot(data, scene).require("P", *(("time",) if t is None else ()))
    t = snap.time if t is None else t
    x, p = snap.x[:, 0], snap.P
    exact = sod_tube_exact(x, t, scene.meta)
    folded = sod_tube_exact(np.abs(x), t, scene.meta)
    h_c = sph.smoothing_length(folded["rho_star_r"] / scene.mass[0], scene.dimension, nngb)
    # exact profile on a fine grid for l1_error's interpolation
    grid = np.linspace(-1.0, 1.0, 20001)[:-1]
    ex_grid = sod_tube_exact(grid, t, scene.meta)
    return dict(
        l1_rho=l1_error(x, snap.rho, grid, ex_grid["rho"]),
        l1_p=l1_error(x, p, grid, ex_grid["p"]),
        l1_vx=l1_error(x, snap.v[:, 0], grid, ex_grid["u"]),
        blip=contact_blip(np.abs(x), p, t, folded, h_c),
        blip_halfwidth=float(h_c),
        p_star=float(exact["p_star"]), x_contact=float(folded["x_contact"]),
        rarefaction_plateau=_plateau(np.abs(x), p, folded),
        star_density=_plateau(np.abs(x), snap.rho, folded),
        rho_star=float(exact["rho_star_l"]),
        # the pressure of the right star state (contact to shock) against the left one's
        contact_step=(_plateau(np.abs(x), p, folded, ("x_contact", "x_shock_r"))
                      - _plateau(np.abs(x), p, folded)) / float(exact["p_star"]),
    )


def _plateau(x, p, exact, region=("x_tail_l", "x_contact")):
    """Median of ``p`` (P, or rho) over the particles in the middle half of a
    region of the exact solution: by default between the rarefaction tail and
    the contact (the left, dense star state), a check of the rarefaction plateau."""
    lo, hi = exact[region[0]], exact[region[1]]
    span = hi - lo
    sel = (x > lo + 0.25 * span) & (x < hi - 0.25 * span)
    return float(np.median(p[sel])) if sel.any() else float("nan")


def kh_amplitudes(scene, snapshots):
    """Mode amplitude of every snapshot: McNally's definition for the McNally
    scene, its generalisation (wavelength 0.5, interfaces at y = 0.25, 0.75) for
    the sharp 4:1 setup; particle volumes m / rho.  ``snapshots``: any forms
    :func:`snapshot` reads."""
    out = []
    for data in snapshots:
        s = snapshot(data, scene).require("mass")
        volume = s.mass / s.rho
        x, y, vy = s.x[:, 0], s.x[:, 1], s.v[:, 1]
        if scene.meta.get("variant") == "mcnally":
            out.append(kh_mode_amplitude_mcnally(x, y, vy, volume))
        else:
            out.append(kh_mode_amplitude(x, y, vy, volume, scene.meta["wavelength"],
                                                  scene.meta["y_interfaces"]))
    return np.array(out)


def detached_fraction(data, scene, radius=2.0, threshold=1.0 / 3.0):
    """Particle-scale break-up of the interfaces between the particle types.

    A particle is *detached* when fewer than ``threshold`` times the count of a
    uniform phase, V_D ``radius``^D, of its own type lie within ``radius`` s_t
    of it (s_t = (m_t / rho_t)^(1/D), the spacing of its type in the initial
    state ``scene``): a drop or a filament about one particle wide inside the
    other phase (a flat interface leaves about half the count, a line of
    particles 2 radius).  Returns the number detached over the number of
    particles in one row along every interface (``scene.meta['y_interfaces']``,
    the box length along x): 0 for intact interfaces, ~1 when a row's worth of
    particles has broken off.  ``data``: any form :func:`snapshot` reads.
    """
    from scipy.spatial import cKDTree

    s = snapshot(data, scene)
    dim = scene.dimension
    lo = np.array([b[0] for b in scene.box[:dim]])
    size = np.array([b[1] - b[0] for b in scene.box[:dim]])
    pos = np.mod(s.x[:, :dim] - lo, size)
    pos[pos >= size] = 0.0
    expected = sph.ball_volume(dim) * radius**dim
    detached, row = 0, 0.0
    for t in np.unique(scene.type):
        spacing = float(np.median(scene.mass[scene.type == t] / scene.rho[scene.type == t])) ** (1.0 / dim)
        mine = pos[s.type == t]
        counts = cKDTree(mine, boxsize=size).query_ball_point(mine, radius * spacing, return_length=True) - 1
        detached += int(np.count_nonzero(counts < threshold * expected))
        row += len(scene.meta["y_interfaces"]) * size[0] / spacing ** (dim - 1) * np.prod(size[2:dim])
    return detached / row


def growth_rate(t, M, window):
    """Largest e-folding rate of M over any time interval of length ``window``
    (log-slope between samples), in 1/time."""
    t, M = np.asarray(t), np.asarray(M)
    best = -np.inf
    for i in range(len(t)):
        j = np.searchsorted(t, t[i] + window - 1e-12)
        if j < len(t):
            best = max(best, np.log(M[j] / M[i]) / (t[j] - t[i]))
    return float(best)


def square_metrics_nd(scene, snap0, snap, corner=0.05):
    """The shape metrics of :func:`square_metrics` in D dimensions
    (the same definitions with 2^D corner boxes; equal to it in 2-D).  ``snap0``,
    ``snap``: the initial and a later snapshot, any forms
    :func:`snapshot` reads."""
    dim = scene.dimension
    side, center = scene.meta["side"], np.asarray(scene.meta["center"])
    half = 0.5 * side
    snap0, snap = snapshot(snap0, scene), snapshot(snap, scene).require("P")
    inner0 = snap0.type == 1

    def offsets(s):
        d = s.x[:, :dim] - center
        return d - np.round(d)

    def corner_index(d):
        inside_c = np.all((np.abs(d) < half) & (np.abs(d) > half - corner), axis=1)
        idx = np.sum((d > 0) * (2 ** np.arange(dim)), axis=1)
        return np.where(inside_c, idx, -1)

    d0, d1 = offsets(snap0), offsets(snap)
    inside = np.all(np.abs(d1) < half, axis=1)
    start = np.where(inner0, corner_index(d0), -1)
    sel = start >= 0
    v = snap.v[:, :dim]
    p = snap.P
    return dict(inside_fraction=float(np.mean(inside[inner0])),
                corner_retention=float(np.mean(corner_index(d1)[sel] == start[sel])),
                outer_intruders=int(np.count_nonzero(inside & ~inner0)),
                v_rms=float(np.sqrt(np.mean(np.sum(v * v, axis=1)))),
                p_l1=float(np.mean(np.abs(p - scene.meta["pressure"]))),
                corner_particles=int(np.count_nonzero(sel)))


# ---------------------------------------------------------------------------
# Metrics of the stability envelope (sphdi.extremes): dumps with the columns
# of compute disph/atom (c_st[1] = h, c_st[2] = n)
# ---------------------------------------------------------------------------


def mass_by_type(scene):
    """The particle mass of every type of ``scene``, indexed by type (entry 0 unused)."""
    out = np.zeros(int(scene.type.max()) + 1)
    for t in np.unique(scene.type):
        out[int(t)] = scene.mass[scene.type == t][0]
    return out


def positions(snapshot, dimension):
    """(N, dimension) positions of a dump."""
    return np.column_stack([snapshot[c] for c in "xyz"[:dimension]])


def radius(snapshot, dimension, center=0.0):
    """Distance of every particle of a dump from ``center``."""
    return np.linalg.norm(positions(snapshot, dimension) - center, axis=1)


def _periodic_tree(snapshot, scene):
    """A k-d tree of a dump's positions in the periodic box of ``scene`` (shifted
    to [0, size)); returns (tree, positions, box size)."""
    from scipy.spatial import cKDTree

    dim = scene.dimension
    lo = np.array([b[0] for b in scene.box[:dim]])
    size = np.array([b[1] - b[0] for b in scene.box[:dim]])
    pos = np.mod(positions(snapshot, dim) - lo, size)
    pos[pos >= size] = 0.0
    return cKDTree(pos, boxsize=size), pos, size


def kernel_density(snapshot, scene):
    """rho_i = sum_j m_j W(r_ij, h_i) (cubic spline, support 2 h_i, j = i included)
    with the h_i of the run (dump column c_st[1]): a mass density computed the
    same way for every scheme, from where the particles are."""
    dim = scene.dimension
    tree, pos, size = _periodic_tree(snapshot, scene)
    mass = mass_by_type(scene)[snapshot["type"].astype(int)]
    h = snapshot["c_st[1]"]
    sigma = sph.cubic_sigma(dim)
    rho = np.empty(len(pos))
    # the pairs of CHUNK particles at a time, as flat arrays (i, j)
    for lo in range(0, len(pos), CHUNK):
        rows = np.arange(lo, min(lo + CHUNK, len(pos)))
        neighbors = tree.query_ball_point(pos[rows], 2.0 * h[rows])
        i = np.repeat(rows, [len(nb) for nb in neighbors])
        j = np.concatenate(neighbors).astype(int)
        d = pos[j] - pos[i]
        d -= size * np.round(d / size)
        w = sph.cubic_w(np.linalg.norm(d, axis=1) / h[i])
        rho[rows] = sigma / h[rows] ** dim * np.bincount(i - lo, weights=mass[j] * w, minlength=len(rows))
    return rho


CHUNK = 8192    # particles per block of kernel_density's pairs (memory ~ CHUNK x neighbors)


def conditioning(snapshot, scene):
    """kappa_i = 1/(n_i dV_i) = rho_i/(m_i n_i): the inverse number density against
    the scheme's volume element dV_i = m_i/rho_i (1 for equal-mass SSPH; DISPH
    departs from 1 at contacts, by up to ~2 at ratio 10-100, and by decades where
    cold particles sit next to hot ones).  Returns max kappa."""
    mass = mass_by_type(scene)[snapshot["type"].astype(int)]
    return float(np.max(snapshot["c_rho"] / (mass * snapshot["c_st[2]"])))


def binned(r, q, edges, stat=np.mean):
    """(centres, value) of q in the bins of r (empty bins dropped)."""
    idx = np.digitize(r, edges) - 1
    centres, values = [], []
    for b in range(len(edges) - 1):
        sel = idx == b
        if sel.any():
            centres.append(0.5 * (edges[b] + edges[b + 1]))
            values.append(stat(q[sel]))
    return np.array(centres), np.array(values)


def peak_position(x, y):
    """Position of the maximum of y(x), refined by the parabola through the
    largest sample and its two neighbors (x equally spaced)."""
    k = int(np.argmax(y))
    if 0 < k < len(y) - 1:
        y0, y1, y2 = y[k - 1:k + 2]
        curvature = y0 - 2.0 * y1 + y2
        if curvature < 0:
            return float(x[k] + 0.5 * (y0 - y2) / curvature * (x[k + 1] - x[k]))
    return float(x[k])


def smoothed_radial(profile, centres, h, dimension, points=32):
    """A radial profile smoothed with the cubic spline, as a kernel sum sees it.

    Returns (f * W_h)(r_c) = integral f(|x|) W(|x - x_c|, h_c) d^D x at the
    points x_c = (r_c, 0, ...) of ``centres`` with the smoothing lengths ``h``
    (one per centre): ``profile`` maps radii to values.  Midpoint quadrature on
    ``points``^D cells of the kernel's support cube, weights normalised to 1.
    The kernel density of :func:`kernel_density` of a perfect particle
    realisation of f tends to this; a discontinuity comes out as a ramp of
    width ~4h whose peak sits behind the jump.
    """
    g = (np.arange(points) + 0.5) / points * 4.0 - 2.0
    y = np.stack(np.meshgrid(*[g] * dimension, indexing="ij"), axis=-1).reshape(-1, dimension)
    s = np.linalg.norm(y, axis=1)
    y, w = y[s < 2.0], sph.cubic_w(s[s < 2.0])
    w /= w.sum()
    values = np.empty(len(centres))
    for k, (rc, hc) in enumerate(zip(centres, h)):
        x = hc * y
        x[:, 0] += rc
        values[k] = np.sum(w * profile(np.linalg.norm(x, axis=1)))
    return values


def shocked_radius(u, mass, u_post, rho_ambient, dimension):
    """The radius of a ball of ambient density holding the mass of the particles
    with u > u_post / 2: for a blast into uniform gas at rest, where every
    particle behind the shock is at least as hot as the post-shock gas, the
    shock's position in mass.  A shock smoothed over a few h is counted at the
    middle of its rise in u, not at a kernel-smoothed peak, so the estimate
    does not shift with h."""
    shocked = np.sum(np.broadcast_to(mass, np.shape(u))[np.asarray(u) > 0.5 * u_post])
    return float((shocked / (sph.ball_volume(dimension) * rho_ambient)) ** (1.0 / dimension))


def energy_error(thermo):
    """max |E(t) - E(0)| / E(0) of kinetic + thermal energy over the thermo output."""
    if not thermo or len(thermo.get("etotal", [])) == 0:
        return float("nan")
    e = thermo["etotal"]
    return float(np.max(np.abs(e - e[0])) / abs(e[0]))


def energy_change(thermo):
    """(E_end - E_0) / |E_0| of kinetic + thermal energy over the thermo output
    (NaN with fewer than two rows): the energy error of the standard tests."""
    e = thermo.get("etotal") if thermo else None
    if e is None or len(e) < 2:
        return float("nan")
    return float((e[-1] - e[0]) / abs(e[0]))


def nearest_neighbor_distance(snapshot, scene):
    """Distance of every particle of a dump to its nearest neighbor (periodic box of ``scene``)."""
    tree, pos, _ = _periodic_tree(snapshot, scene)
    d, _ = tree.query(pos, k=2)
    return d[:, 1]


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
    if pair_virial is None:
        V_visc = np.zeros_like(a)
    else:
        V_visc = (np.asarray(pair_virial, float) - eps * E_c * a ** (1.0 - eps)) / a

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
    a density, see doc/cosmology.md), and the median temperature of the gas below
    the mean density."""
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
    # the gas below the mean density: the voids, which only cool adiabatically
    result["thin_median_temperature"] = float(np.median(temperature[thin])) if thin.any() else float("nan")
    return result
