"""The standard test problems of density-independent SPH (pure numpy): a uniform
gas, the Sod shock tube, the Kelvin-Helmholtz instability (the sharp 4:1 setup and
McNally et al. 2012) and the hydrostatic square.  The conventions (periodic boxes,
equal masses, resolution ``n``, glass or lattice) are those of :mod:`sphdi.scenes`.
"""
import numpy as np

from ..analysis import kh_timescale
from .base import _SQRT3, Scene, _box_with_z, _check_dimension, _lattice_kind, _region_scene, _wrap

# thickness of the thin 3-D slab of the sharp 4:1 Kelvin-Helmholtz test (the 2-D
# setup extruded; validate's 'slab' variant and the scene kh-slab)
KH_SLAB_THICKNESS = 0.125

# ---------------------------------------------------------------------------
# Builders of the standard tests
# ---------------------------------------------------------------------------


def uniform(n=16, dimension=3, rho=1.0, pressure=1.0, gamma=5.0 / 3.0, length=1.0,
            lattice_kind="glass", jitter=0.0, seed=0):
    """Uniform gas at rest in the periodic box [0, length)^D, ``n`` particles
    per unit length, type 1."""
    _check_dimension(dimension)
    box = tuple((0.0, length) for _ in range(dimension))
    regions = [dict(name="uniform", boxes=[box], n=n, type=1, rho=rho, p=pressure)]
    x, mass, u, rho_p, ptype, info = _region_scene(regions, 0, box, dimension, gamma,
                                                   lattice_kind, jitter, seed)
    full_box = box if dimension == 3 else _box_with_z(box, info[0]["spacing"])
    meta = dict(name="uniform", n=n, rho=rho, pressure=pressure, length=length,
                lattice_kind=lattice_kind, jitter=jitter, regions=info, spacing_min=info[0]["spacing"])
    return Scene(x, np.zeros_like(x), mass, u, rho_p, ptype, full_box, dimension,
                 (True, True, True), gamma, meta)


def sod(n_left=64, dimension=3, gamma=1.4, left=(1.0, 1.0), right=(0.125, 0.1),
        cross_section_cells=6, lattice_kind="glass", jitter=0.0, seed=0):
    """Sod shock tube as a mirrored periodic tube (Sod 1978 states by default).

    Domain x in [-1, 1), periodic; the left/dense state (rho, P) = ``left`` for
    |x| < 0.5 (type 1), the right/sparse state ``right`` elsewhere (type 2); at
    rest.  There are two mirror-image interfaces, at x = -0.5 and x = +0.5; the
    analysis uses the one at +0.5 (Riemann problem with x0 = 0.5, dense on the
    left, valid for 0 <= x < 1) or the whole tube via
    :func:`sphdi.analysis.sod_tube_exact`, which is exact until the waves of
    the two interfaces meet (t ~ 0.29 for the Sod states).

    ``n_left`` = particles per unit length in the dense state (the particle
    mass gives it exactly density left[0]); the sparse spacing is larger by
    (rho_l/rho_r)^(1/D).  The cross-section (y, and z in 3-D) is periodic with
    width ``cross_section_cells`` sparse spacings.

    ``meta['left']``/``meta['right']`` hold the achieved states (rho, p, u)
    that the exact solution should use; ``meta['nominal']`` the requested ones.
    """
    _check_dimension(dimension)
    (rho_l, p_l), (rho_r, p_r) = left, right
    n_right = n_left * (rho_r / rho_l) ** (1.0 / dimension)
    width = cross_section_cells / n_right
    cross = [(0.0, width)] * (dimension - 1)
    box = tuple([(-1.0, 1.0)] + cross)
    regions = [dict(name="left", boxes=[tuple([(-0.5, 0.5)] + cross)], n=n_left, type=1, rho=rho_l, p=p_l),
               dict(name="right", boxes=[tuple([(0.5, 1.5)] + cross)], n=n_right, type=2, rho=rho_r, p=p_r)]
    x, mass, u, rho, ptype, info = _region_scene(regions, 0, box, dimension, gamma,
                                                 lattice_kind, jitter, seed)
    spacing_min = min(r["spacing"] for r in info)
    full_box = box if dimension == 3 else _box_with_z(box, spacing_min)
    meta = dict(name="sod", n_left=n_left, cross_section_cells=cross_section_cells, width=width,
                lattice_kind=lattice_kind, jitter=jitter, gamma=gamma,
                domain=(-1.0, 1.0), x_interface=0.5,
                left=dict(rho=info[0]["density"], p=p_l, u=0.0),
                right=dict(rho=info[1]["density"], p=p_r, u=0.0),
                nominal=dict(left=dict(rho=rho_l, p=p_l, u=0.0), right=dict(rho=rho_r, p=p_r, u=0.0)),
                regions=info, spacing_min=spacing_min)
    return Scene(x, np.zeros_like(x), mass, u, rho, ptype, full_box, dimension,
                 (True, True, True), gamma, meta)


def kelvin_helmholtz(variant="seed", n=64, dimension=2, slab_thickness=None, lattice_kind=None,
                     jitter=0.0, seed=0, density_ratio=2.0):
    """Kelvin-Helmholtz shear layer in the unit periodic box.

    variant='seed' (Price 2008 style, as in Saitoh & Makino 2013; the sharp 4:1 setup):
        rho = 4 for 0.25 <= y < 0.75 (type 1), rho = 1 elsewhere (type 2);
        P = 2.5, gamma = 5/3; vx = +0.5 in the dense layer, -0.5 outside;
        vy = delta sin(2 pi x / lambda) [exp(-(y-0.25)^2/(2 s^2)) + exp(-(y-0.75)^2/(2 s^2))]
        with lambda = 0.5, delta = 0.025, s = 0.05.  Sharp interfaces.
        dimension 2, or 3: a unit cube (slab_thickness None) or a thin periodic
        slab z in [0, slab_thickness).  ``n`` = particles per unit length in the
        rho = 1 region.
    variant='mcnally' (McNally, Lyra & Passy 2012, 2-D only):
        smoothed profile with rho1 = 1, rho2 = 2, U1 = +0.5, U2 = -0.5, L = 0.025,
        rho_m = (rho1 - rho2)/2, U_m = (U1 - U2)/2:
            rho = rho1 - rho_m exp((y - 1/4)/L),  vx = U1 - U_m exp((y - 1/4)/L)   0 <= y < 1/4
                  rho2 + rho_m exp((1/4 - y)/L),       U2 + U_m exp((1/4 - y)/L)   1/4 <= y < 1/2
                  rho2 + rho_m exp((y - 3/4)/L),       U2 + U_m exp((y - 3/4)/L)   1/2 <= y < 3/4
                  rho1 - rho_m exp((3/4 - y)/L),       U1 - U_m exp((3/4 - y)/L)   3/4 <= y < 1
        vy = 0.01 sin(4 pi x), P = 2.5, gamma = 5/3.  Type 1 for 1/4 <= y < 3/4.
        ``density_ratio`` rho2/rho1 (default McNally's 2; the sharp setup's contrast 4
        gives its setup with smoothed, well-posed interfaces).
        Equal masses: particles are placed in rows whose y positions come from
        the inverse cumulative mass M^-1 (see :func:`_mcnally_rows`); ``n`` =
        particles per unit length in the rho1 region.

    ``lattice_kind`` defaults to glass for 'seed' and to square rows ('cubic';
    or 'hex') for 'mcnally', whose equal-mass rows have no glass form.

    meta holds the profile parameters, ``wavelength``, ``y_interfaces`` (for
    :func:`sphdi.analysis.kh_mode_amplitude`) and ``tau_kh``.
    """
    _check_dimension(dimension)
    if variant == "seed":
        return _kh_seed(n, dimension, slab_thickness, lattice_kind or "glass", jitter, seed)
    if variant == "mcnally":
        if dimension != 2 or slab_thickness is not None:
            raise ValueError("the McNally et al. (2012) setup is 2-D")
        if jitter:
            raise ValueError("jitter is not supported for the McNally setup")
        return _kh_mcnally(n, lattice_kind or "cubic", density_ratio)
    raise ValueError(f"unknown KH variant {variant!r} (use 'seed' or 'mcnally')")


def _kh_seed(n, dimension, slab_thickness, lattice_kind, jitter, seed):
    """The sharp 4:1 (Price 2008) KH setup; see :func:`kelvin_helmholtz`."""
    rho_dense, rho_sparse, pressure, gamma = 4.0, 1.0, 2.5, 5.0 / 3.0
    v_shear, delta, wavelength, sigma = 0.5, 0.025, 0.5, 0.05
    if dimension == 2:
        if slab_thickness is not None:
            raise ValueError("slab_thickness is for 3-D only")
        extra = []
    else:
        extra = [(0.0, 1.0 if slab_thickness is None else float(slab_thickness))]
    box = tuple([(0.0, 1.0), (0.0, 1.0)] + extra)
    n_dense = n * (rho_dense / rho_sparse) ** (1.0 / dimension)
    regions = [dict(name="dense", boxes=[tuple([(0.0, 1.0), (0.25, 0.75)] + extra)], n=n_dense,
                    type=1, rho=rho_dense, p=pressure),
               dict(name="sparse", boxes=[tuple([(0.0, 1.0), (0.75, 1.25)] + extra)], n=n,
                    type=2, rho=rho_sparse, p=pressure)]
    x, mass, u, rho, ptype, info = _region_scene(regions, 1, box, dimension, gamma,
                                                 lattice_kind, jitter, seed)
    v = np.zeros_like(x)
    v[:, 0] = np.where(ptype == 1, v_shear, -v_shear)
    y = x[:, 1]
    v[:, 1] = delta * np.sin(2.0 * np.pi * x[:, 0] / wavelength) * (
        np.exp(-(y - 0.25) ** 2 / (2.0 * sigma**2)) + np.exp(-(y - 0.75) ** 2 / (2.0 * sigma**2)))
    spacing_min = min(r["spacing"] for r in info)
    full_box = box if dimension == 3 else _box_with_z(box, spacing_min)
    meta = dict(name="kh_seed", variant="seed", n=n, slab_thickness=slab_thickness,
                lattice_kind=lattice_kind, jitter=jitter, rho1=rho_dense, rho2=rho_sparse,
                pressure=pressure, v_shear=v_shear, delta=delta, sigma=sigma, wavelength=wavelength,
                y_interfaces=(0.25, 0.75), tau_kh=kh_timescale(rho_dense, rho_sparse, wavelength, 2 * v_shear),
                regions=info, spacing_min=spacing_min)
    return Scene(x, v, mass, u, rho, ptype, full_box, dimension, (True, True, True), gamma, meta)


class _McNallyProfile:
    """Density/velocity profile of McNally, Lyra & Passy (2012) on 0 <= y < 1/2
    (the upper half is the mirror image y -> 1 - y), with the analytic
    cumulative mass M(y) = integral_0^y rho dy'."""

    def __init__(self, rho1=1.0, rho2=2.0, u1=0.5, u2=-0.5, smoothing=0.025):
        self.rho1, self.rho2, self.u1, self.u2, self.L = rho1, rho2, u1, u2, smoothing
        self.rho_m = 0.5 * (rho1 - rho2)
        self.u_m = 0.5 * (u1 - u2)

    def _halves(self, y, outer, inner, mean):
        """Evaluate a profile given by its outer/inner plateau values and half-jump."""
        y = np.minimum(y, 1.0 - y)  # mirror the upper half
        lower = y < 0.25
        ex = np.where(lower, np.exp((y - 0.25) / self.L), np.exp((0.25 - y) / self.L))
        return np.where(lower, outer - mean * ex, inner + mean * ex)

    def rho(self, y):
        return self._halves(np.asarray(y, dtype=float), self.rho1, self.rho2, self.rho_m)

    def vx(self, y):
        return self._halves(np.asarray(y, dtype=float), self.u1, self.u2, self.u_m)

    def cumulative_mass(self, y):
        """M(y) per unit length in x, for 0 <= y <= 1/2."""
        y = np.asarray(y, dtype=float)
        L, r1, r2, rm = self.L, self.rho1, self.rho2, self.rho_m
        e0 = np.exp(-0.25 / L)
        m_lower = r1 * y - rm * L * (np.exp((np.minimum(y, 0.25) - 0.25) / L) - e0)
        m_quarter = 0.25 * r1 - rm * L * (1.0 - e0)
        m_upper = m_quarter + r2 * (y - 0.25) + rm * L * (1.0 - np.exp((0.25 - y) / L))
        return np.where(y < 0.25, m_lower, m_upper)

    def inverse_cumulative_mass(self, q, iterations=64):
        """y in [0, 1/2] with M(y) = q, by vectorised bisection (M is increasing)."""
        q = np.asarray(q, dtype=float)
        lo, hi = np.zeros_like(q), np.full_like(q, 0.5)
        for _ in range(iterations):
            mid = 0.5 * (lo + hi)
            below = self.cumulative_mass(mid) < q
            lo, hi = np.where(below, mid, lo), np.where(below, hi, mid)
        return 0.5 * (lo + hi)


def _mcnally_rows(profile, n, lattice_kind):
    """Equal-mass particle rows for the lower half 0 <= y < 1/2 of the McNally profile.

    Local lattice with area per particle A = m / rho(y): spacing along a row
    dx = sqrt(A / alpha), between rows dy = alpha dx, alpha = 1 (square) or
    sqrt(3)/2 (hexagonal).  Built upwards from y = 0 with a trial mass
    m0 = rho1 / n^2: each row gets n_j = round(1 / dx) particles (dx evaluated
    at the row's mass centre) and takes the band of mass n_j m0 above the
    previous one.  The last row is kept if more than half of it fits below
    y = 1/2.  The mass is then rescaled, m = M(1/2) / sum n_j, so the rows fill
    the half box exactly, and each row sits at the mass centre of its band,
    y_j = M^-1(m (sum_{k<j} n_k + n_j / 2)) (unit box width).  In the plateaus
    all rows have the same count, so the lattice is regular there.
    Returns (row_y, row_counts, mass).
    """
    alpha = 1.0 if _lattice_kind(lattice_kind) == "cubic" else _SQRT3 / 2.0
    half_mass = float(profile.cumulative_mass(0.5))
    trial_mass = profile.rho1 / n**2
    counts, below = [], 0.0
    while True:
        # Estimate the row's density at its mass centre with a nominal row mass.
        centre_guess = profile.inverse_cumulative_mass(min(below + 0.5 * n * trial_mass, half_mass))
        count = int(round(np.sqrt(alpha * profile.rho(centre_guess) / trial_mass)))
        if below + count * trial_mass > half_mass:
            if below + 0.5 * count * trial_mass <= half_mass:
                counts.append(count)
            break
        counts.append(count)
        below += count * trial_mass
    counts = np.array(counts)
    mass = half_mass / counts.sum()
    before = np.concatenate([[0], np.cumsum(counts)[:-1]])
    row_y = profile.inverse_cumulative_mass(mass * (before + 0.5 * counts))
    return row_y, counts, mass


def _kh_mcnally(n, lattice_kind, density_ratio=2.0):
    """McNally, Lyra & Passy (2012) KH setup with equal-mass rows; see :func:`kelvin_helmholtz`."""
    profile = _McNallyProfile(rho2=density_ratio)
    pressure, gamma, amplitude, wavelength = 2.5, 5.0 / 3.0, 0.01, 0.5
    hexagonal = _lattice_kind(lattice_kind) == "hex"
    row_y, counts, mass = _mcnally_rows(profile, n, lattice_kind)
    xs, ys = [], []
    for j, (y_j, n_j) in enumerate(zip(row_y, counts)):
        # Upper-half rows are mirror images; their stagger phase is flipped so
        # that rows alternate across y = 1/2 and across the periodic boundary.
        phase_lower, phase_upper = (0.25 + 0.5 * (j % 2), 0.75 - 0.5 * (j % 2)) if hexagonal else (0.5, 0.5)
        xs += [(np.arange(n_j) + phase_lower) / n_j, (np.arange(n_j) + phase_upper) / n_j]
        ys += [np.full(n_j, y_j), np.full(n_j, 1.0 - y_j)]
    x = np.zeros((int(2 * counts.sum()), 3))
    x[:, 0] = np.concatenate(xs)
    x[:, 1] = np.concatenate(ys)
    box = ((0.0, 1.0), (0.0, 1.0))
    _wrap(x, box, 2)
    rho = profile.rho(x[:, 1])
    v = np.zeros_like(x)
    v[:, 0] = profile.vx(x[:, 1])
    v[:, 1] = amplitude * np.sin(4.0 * np.pi * x[:, 0])
    ptype = np.where((x[:, 1] >= 0.25) & (x[:, 1] < 0.75), 1, 2)
    spacing_min = np.sqrt(mass / profile.rho2)
    meta = dict(name="kh_mcnally", variant="mcnally", n=n, lattice_kind=lattice_kind,
                rho1=profile.rho1, rho2=profile.rho2, u1=profile.u1, u2=profile.u2,
                smoothing=profile.L, amplitude=amplitude, pressure=pressure, wavelength=wavelength,
                y_interfaces=(0.25, 0.75),
                tau_kh=kh_timescale(profile.rho1, profile.rho2, wavelength, profile.u1 - profile.u2),
                rows=2 * len(counts), spacing_min=spacing_min)
    return Scene(x, v, np.full(len(x), mass), pressure / ((gamma - 1.0) * rho), rho, ptype,
                 _box_with_z(box, spacing_min), 2, (True, True, True), gamma, meta)


def square(n=64, dimension=2, density_ratio=4.0, side=0.5, rho_out=1.0, pressure=2.5,
           gamma=5.0 / 3.0, lattice_kind="glass", jitter=0.0, seed=0):
    """Hydrostatic square (cube in 3-D) in the unit periodic box, at rest.

    rho = density_ratio * rho_out inside the centred square of side ``side``
    (type 1), rho_out outside (type 2), uniform pressure (Saitoh & Makino 2013
    hydrostatic test: ratio 4, P = 2.5, gamma = 5/3).  ``n`` = particles per
    unit length outside; the mass gives the outside exactly rho_out.

    The outside is filled as D boxes: along axis k, the slab from the square's
    upper face to its lower face through the periodic boundary, spanning the
    square's extent in the axes before k and the full box in the axes after k.
    """
    _check_dimension(dimension)
    center = 0.5
    lo_sq, hi_sq = center - 0.5 * side, center + 0.5 * side
    box = tuple((0.0, 1.0) for _ in range(dimension))
    outer_boxes = []
    for k in range(dimension):
        outer_boxes.append(tuple([(lo_sq, hi_sq)] * k + [(hi_sq, lo_sq + 1.0)] + [(0.0, 1.0)] * (dimension - k - 1)))
    n_in = n * density_ratio ** (1.0 / dimension)
    regions = [dict(name="inner", boxes=[tuple([(lo_sq, hi_sq)] * dimension)], n=n_in, type=1,
                    rho=density_ratio * rho_out, p=pressure),
               dict(name="outer", boxes=outer_boxes, n=n, type=2, rho=rho_out, p=pressure)]
    x, mass, u, rho, ptype, info = _region_scene(regions, 1, box, dimension, gamma,
                                                 lattice_kind, jitter, seed)
    spacing_min = min(r["spacing"] for r in info)
    full_box = box if dimension == 3 else _box_with_z(box, spacing_min)
    meta = dict(name="square", n=n, density_ratio=density_ratio, side=side, center=(center,) * dimension,
                rho_out=rho_out, pressure=pressure, lattice_kind=lattice_kind, jitter=jitter,
                regions=info, spacing_min=spacing_min)
    return Scene(x, np.zeros_like(x), mass, u, rho, ptype, full_box, dimension,
                 (True, True, True), gamma, meta)
