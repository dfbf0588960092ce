"""Initial conditions for the stability envelope of SPH-DI (doc/stability.md), pure numpy.

Every builder returns a :class:`sphdi.scenes.Scene` (the lattices come from
:func:`sphdi.scenes.lattice`).  All boxes are periodic; scenes with vacuum
(Noh, blob, graded disc) leave empty space around the gas, wide enough that
no particle crosses the box during the run, so "vacuum" means no particles.

* :func:`sedov`          Sedov-Taylor blast, kernel-weighted energy deposit
* :func:`noh`            Noh implosion (cold ball falling in at speed v0)
* :func:`blob`           gas ball expanding into vacuum
* :func:`square_contrast` hydrostatic square at a large density ratio, by
  lattice spacing (equal masses) or by particle mass (equal spacing)
* :func:`graded_disc`    2-D disc at uniform pressure whose spacing (hence h)
  grows geometrically with radius over several decades
* :func:`glass_box`      uniform gas at rest (glass or lattice) for long runs
"""
import numpy as np

from .. import sph
from .base import Scene, lattice
from .standard import square, uniform


def _full_box(box, dimension, spacing):
    box = tuple(tuple(map(float, b)) for b in box[:dimension])
    if dimension == 2:
        box = box + ((-0.5 * spacing, 0.5 * spacing),)
    return box


def _check_dimension(dimension):
    if dimension not in (2, 3):
        raise ValueError("dimension must be 2 or 3")


# ---------------------------------------------------------------------------
# Sedov-Taylor
# ---------------------------------------------------------------------------


def sedov(n=32, dimension=3, energy=1.0, rho=1.0, p0=1e-6, gamma=5.0 / 3.0, nngb=None,
          lattice_kind="hex", length=1.0, seed=0):
    """Sedov-Taylor blast in the periodic box [-length/2, length/2)^D.

    Uniform gas rho, pressure ``p0``, at rest; ``n`` particles per unit length
    (type 1, equal masses).  The energy ``energy`` is added as thermal energy to
    the central particles with kernel weights: u_i += E w_i / (m sum_j w_j),
    w_i = W(|r_i|, h_dep) (cubic spline, support 2 h_dep), h_dep the smoothing
    length of the medium for ``nngb`` neighbors (50 in 3-D, 20 in 2-D), so
    about ``nngb`` particles share E and the total thermal energy is exactly
    E + (background).  In 2-D, E is the energy per unit length of the
    equivalent cylinder (the Sedov solution with j = 2).

    meta: energy, rho, p0, h_dep, n_deposit (particles with w > 0),
    pressure_ratio = max P_i / p0, and the comparison radius limit
    ``r_max`` = 0.4 length (the shock must stay inside it; see
    :func:`sphdi.exact.sedov.shock_time`).
    """
    _check_dimension(dimension)
    nngb = float(nngb if nngb is not None else sph.default_nngb(dimension))
    half = 0.5 * length
    box = [(-half, half)] * dimension
    x = lattice(lattice_kind, n, box, dimension, seed=seed)
    count = len(x)
    volume = length**dimension
    mass = rho * volume / count
    h_dep = sph.smoothing_length(count / volume, dimension, nngb)
    r = np.linalg.norm(x[:, :dimension], axis=1)
    w = sph.cubic_w(r / h_dep)
    u0 = p0 / ((gamma - 1.0) * rho)
    u = np.full(count, u0) + energy * w / (mass * w.sum())
    spacing = (volume / count) ** (1.0 / dimension)
    meta = dict(name=f"sedov{dimension}d", n=n, energy=energy, rho=rho, p0=p0, gamma=gamma,
                nngb=nngb, h_dep=h_dep, n_deposit=int(np.count_nonzero(w > 0)),
                pressure_ratio=float((gamma - 1.0) * rho * u.max() / p0), length=length,
                lattice_kind=lattice_kind, spacing=spacing, spacing_min=spacing, r_max=0.4 * length)
    return Scene(x, np.zeros_like(x), np.full(count, mass), u, np.full(count, rho),
                 np.ones(count, dtype=int), _full_box(box, dimension, spacing), dimension,
                 (True, True, True), gamma, meta)


# ---------------------------------------------------------------------------
# Noh
# ---------------------------------------------------------------------------


def noh(n=64, dimension=2, radius=1.0, v0=1.0, rho=1.0, u0=1e-6, gamma=5.0 / 3.0,
        lattice_kind="hex", padding=0.25, seed=0):
    """Noh implosion: a ball of radius ``radius`` of cold gas (rho, u0), every
    particle moving towards the centre at speed ``v0``; vacuum outside.

    ``n`` particles per unit length, equal masses, type 1.  The periodic box is
    the ball's bounding box widened by ``padding`` x radius on every side (the
    gas only falls inwards).  Exact solution (Noh 1987), shock radius
    r_s = (gamma - 1) v0 t / 2, post-shock density rho ((gamma+1)/(gamma-1))^D
    (16 in 2-D, 64 in 3-D for gamma = 5/3), at rest with u = v0^2/2; ahead of
    the shock rho (1 + v0 t / r)^(D-1); see :func:`sphdi.exact.noh.profile`.
    """
    _check_dimension(dimension)
    box = [(-radius, radius)] * dimension
    x = lattice(lattice_kind, n, box, dimension, seed=seed)
    r = np.linalg.norm(x[:, :dimension], axis=1)
    keep = r < radius
    x, r = x[keep], r[keep]
    count = len(x)
    # the achieved number density of the lattice fixes the mass: rho exactly
    number_density = len(keep) / (2.0 * radius) ** dimension
    mass = rho / number_density
    v = np.zeros_like(x)
    nz = r > 0
    v[nz, :dimension] = -v0 * x[nz, :dimension] / r[nz, None]
    spacing = number_density ** (-1.0 / dimension)
    wide = radius * (1.0 + padding)
    full = _full_box([(-wide, wide)] * dimension, dimension, spacing)
    meta = dict(name=f"noh{dimension}d", dimension=dimension, n=n, radius=radius, v0=v0, rho=rho, u0=u0, gamma=gamma,
                lattice_kind=lattice_kind, spacing=spacing, spacing_min=spacing,
                rho_post=rho * ((gamma + 1.0) / (gamma - 1.0)) ** dimension,
                shock_speed=0.5 * (gamma - 1.0) * v0)
    return Scene(x, v, np.full(count, mass), np.full(count, u0), np.full(count, rho),
                 np.ones(count, dtype=int), full, dimension, (True, True, True), gamma, meta)


# ---------------------------------------------------------------------------
# Free surface
# ---------------------------------------------------------------------------


def blob(n=32, dimension=3, radius=0.25, rho=1.0, pressure=1.0, gamma=5.0 / 3.0,
         length=2.0, lattice_kind="hex", seed=0):
    """A ball of uniform gas (rho, pressure, at rest) of radius ``radius`` at the
    centre of the periodic box [-length/2, length/2)^D, vacuum (no particles)
    around it.  ``n`` particles per unit length inside.

    Reference: the gas escapes at most at 2 c0/(gamma - 1) (the vacuum front of
    a rarefaction; 3 c0 for gamma = 5/3, c0 = sqrt(gamma P/rho)), so the outer
    radius must stay below radius + 2 c0 t/(gamma-1); the total energy is
    conserved; mass is conserved by construction.
    """
    _check_dimension(dimension)
    box = [(-radius, radius)] * dimension
    x = lattice(lattice_kind, n, box, dimension, seed=seed)
    number_density = len(x) / (2.0 * radius) ** dimension
    x = x[np.linalg.norm(x[:, :dimension], axis=1) < radius]
    count = len(x)
    mass = rho / number_density
    spacing = number_density ** (-1.0 / dimension)
    c0 = np.sqrt(gamma * pressure / rho)
    meta = dict(name=f"blob{dimension}d", n=n, radius=radius, rho=rho, pressure=pressure,
                gamma=gamma, length=length, c0=c0, front_speed=2.0 * c0 / (gamma - 1.0),
                lattice_kind=lattice_kind, spacing=spacing, spacing_min=spacing)
    half = 0.5 * length
    return Scene(x, np.zeros_like(x), np.full(count, mass),
                 np.full(count, pressure / ((gamma - 1.0) * rho)), np.full(count, rho),
                 np.ones(count, dtype=int), _full_box([(-half, half)] * dimension, dimension, spacing),
                 dimension, (True, True, True), gamma, meta)


# ---------------------------------------------------------------------------
# High-contrast contact
# ---------------------------------------------------------------------------


def square_contrast(n=32, density_ratio=10.0, mode="mass", pressure=2.5, rho_out=1.0,
                    gamma=5.0 / 3.0, side=0.5, lattice_kind="cubic", jitter=0.0, seed=0):
    """Hydrostatic square (2-D, unit periodic box, at rest, uniform pressure)
    with density rho_out * density_ratio inside (type 1) and rho_out outside
    (type 2).

    mode 'spacing': equal masses, the inside lattice denser by
    density_ratio^(1/2) (this is :func:`sphdi.scenes.square`).
    mode 'mass': one lattice of ``n`` per unit length everywhere, the inner
    particles heavier by ``density_ratio`` (needs only n^2 particles at any
    ratio; the h of both sides is the same).  ``jitter`` (in spacings) perturbs
    the lattice: on the perfect lattice DISPH is exactly in equilibrium at any
    mass ratio (its pressure sum does not see the masses).
    """
    if mode == "spacing":
        sc = square(n=n, dimension=2, density_ratio=density_ratio, side=side, rho_out=rho_out,
                           pressure=pressure, gamma=gamma, lattice_kind=lattice_kind, jitter=jitter,
                           seed=seed)
        sc.meta.update(mode="spacing", name="square_spacing")
        return sc
    if mode != "mass":
        raise ValueError(f"unknown mode {mode!r} (use 'mass' or 'spacing')")
    x = lattice(lattice_kind, n, [(0.0, 1.0), (0.0, 1.0)], 2, jitter=jitter, seed=seed)
    x[:, :2] = np.mod(x[:, :2], 1.0)
    lo, hi = 0.5 - 0.5 * side, 0.5 + 0.5 * side
    inner = np.all((x[:, :2] > lo) & (x[:, :2] < hi), axis=1)
    m_out = rho_out / len(x)
    rho = np.where(inner, density_ratio * rho_out, rho_out)
    mass = np.where(inner, density_ratio * m_out, m_out)
    spacing = 1.0 / np.sqrt(len(x))
    meta = dict(name="square_mass", mode="mass", n=n, density_ratio=density_ratio, side=side, jitter=jitter,
                center=(0.5, 0.5), rho_out=rho_out, pressure=pressure, lattice_kind=lattice_kind,
                spacing_min=spacing)
    return Scene(x, np.zeros_like(x), mass, pressure / ((gamma - 1.0) * rho), rho,
                 np.where(inner, 1, 2), _full_box([(0.0, 1.0), (0.0, 1.0)], 2, spacing), 2,
                 (True, True, True), gamma, meta)


# ---------------------------------------------------------------------------
# Resolution extremes
# ---------------------------------------------------------------------------


def graded_disc(per_ring=64, r_min=1e-3, r_max=1.0, pressure=1.0, gamma=5.0 / 3.0, padding=0.5):
    """2-D disc r_min <= r < r_max at uniform pressure whose particle spacing
    grows in proportion to r, so h spans r_max/r_min (3 decades by default) in
    one run.

    ``per_ring`` equal-mass particles on each ring r_k = r_min q^k,
    q = (1 + pi/per_ring)/(1 - pi/per_ring) (ring spacing = arc spacing), each
    ring rotated by half a step against the previous.  Density
    rho(r) = per_ring m / (2 pi r dr) ~ 1/r^2 (m set so rho(r_max) = 1),
    u = P/((gamma-1) rho) ~ r^2: the sound speed ~ r and h ~ r, so the CFL
    step is the same on every ring.  Vacuum inside r_min and outside r_max:
    both edges start to expand on the local sound-crossing time, the rings far
    from both edges stay in equilibrium (meta['ring'] gives every particle's
    ring index, meta['rings'] the count).
    """
    step = 2.0 * np.pi / per_ring
    q = (1.0 + 0.5 * step) / (1.0 - 0.5 * step)
    rings = int(np.ceil(np.log(r_max / r_min) / np.log(q)))
    k = np.arange(rings)
    r_k = r_min * q ** (k + 0.5)
    dr = r_min * q**k * (q - 1.0)
    # mass: rho(r) = per_ring m / (2 pi r dr) = 1 at the outermost ring
    mass = 2.0 * np.pi * r_k[-1] * dr[-1] / per_ring
    phi = step * (np.arange(per_ring)[None, :] + 0.5 * (k[:, None] % 2))
    rr = np.repeat(r_k, per_ring)
    x = np.zeros((rings * per_ring, 3))
    x[:, 0] = (r_k[:, None] * np.cos(phi)).ravel()
    x[:, 1] = (r_k[:, None] * np.sin(phi)).ravel()
    rho_ring = per_ring * mass / (2.0 * np.pi * r_k * dr)
    rho = np.repeat(rho_ring, per_ring)
    u = pressure / ((gamma - 1.0) * rho)
    wide = r_max * (1.0 + padding)
    spacing_min = r_k[0] * step
    meta = dict(name="graded_disc", per_ring=per_ring, r_min=r_min, r_max=r_max, pressure=pressure,
                gamma=gamma, rings=rings, ring=np.repeat(k, per_ring), q=q, spacing_min=spacing_min,
                radius=rr, h_ratio=float(r_k[-1] / r_k[0]))
    return Scene(x, np.zeros_like(x), np.full(len(x), mass), u, rho, np.ones(len(x), dtype=int),
                 _full_box([(-wide, wide), (-wide, wide)], 2, spacing_min), 2, (True, True, True),
                 gamma, meta)


def glass_box(n=16, dimension=3, rho=1.0, pressure=1.0, gamma=5.0 / 3.0, lattice_kind="glass",
              jitter=0.0, seed=0):
    """Uniform gas at rest in the unit periodic box (:func:`sphdi.scenes.uniform`),
    by default on a relaxed glass; the long-run test of a settled state."""
    sc = uniform(n=n, dimension=dimension, rho=rho, pressure=pressure, gamma=gamma,
                        lattice_kind=lattice_kind, jitter=jitter, seed=seed)
    sc.meta["name"] = f"glass{dimension}d"
    return sc
