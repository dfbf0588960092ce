"""The particle state every builder returns (:class:`Scene`), the lattices and
the relaxed glass the regions are filled with (pure numpy; the glass is made once
by LAMMPS and cached).  The conventions are those of :mod:`sphdi.scenes`."""

import hashlib
import json
import os
import shutil
from dataclasses import dataclass, field
from itertools import product
from pathlib import Path

import numpy as np

from .. import sph


@dataclass
class Scene:
    """Particle initial state.

    Attributes
    ----------
    x, v : (N, 3) positions and velocities (z = 0 in 2-D).
    mass : (N,) particle masses.
    u : (N,) specific internal energy.
    rho : (N,) intended density (initial guess for LAMMPS).
    type : (N,) integer particle type >= 1.
    box : ((xlo, xhi), (ylo, yhi), (zlo, zhi)).
    dimension : 2 or 3.
    periodic : three bools.
    gamma : ratio of specific heats (of every type not in ``type_gamma``).
    meta : builder parameters and derived quantities.
    type_gamma : {type: gamma} of the types made of another gas (None: one gas);
        pair disph takes gamma per type (one pair_coeff per type).
    """

    x: np.ndarray
    v: np.ndarray
    mass: np.ndarray
    u: np.ndarray
    rho: np.ndarray
    type: np.ndarray
    box: tuple
    dimension: int
    periodic: tuple
    gamma: float
    meta: dict = field(default_factory=dict)
    type_gamma: dict = None

    @property
    def n(self):
        """Number of particles."""
        return len(self.mass)

    def gamma_of_type(self, t):
        """Ratio of specific heats of particle type ``t``."""
        return float((self.type_gamma or {}).get(int(t), self.gamma))

    @property
    def gammas(self):
        """(N,) ratio of specific heats of every particle."""
        out = np.full(self.n, float(self.gamma))
        for t, g in (self.type_gamma or {}).items():
            out[np.asarray(self.type) == t] = g
        return out

    @property
    def pressure(self):
        """Ideal-gas pressure (gamma_i - 1) rho u of the intended state."""
        return (self.gammas - 1.0) * self.rho * self.u


# ---------------------------------------------------------------------------
# Lattices
# ---------------------------------------------------------------------------

_SQRT3 = np.sqrt(3.0)
# (kind, dimension) -> (cell edge ratios, basis in fractional cell coordinates).
# The basis is offset from the cell corner so that no particle sits on a cell
# (hence region) boundary.
_CELLS = {
    ("cubic", 2): ((1.0, 1.0), [(0.5, 0.5)]),
    ("cubic", 3): ((1.0, 1.0, 1.0), [(0.5, 0.5, 0.5)]),
    # Hexagonal close packing: rectangular cell a x a sqrt(3) holding two rows.
    ("hex", 2): ((1.0, _SQRT3), [(0.25, 0.25), (0.75, 0.75)]),
    # Face-centred cubic (close packed) cell, shifted by a quarter cell.
    ("hex", 3): ((1.0, 1.0, 1.0), [(0.25, 0.25, 0.25), (0.75, 0.75, 0.25),
                                   (0.75, 0.25, 0.75), (0.25, 0.75, 0.75)]),
}


def _lattice_kind(kind):
    """Normalise a lattice name: 'cubic' (square in 2-D) or 'hex'/'hcp'
    (hexagonal in 2-D, fcc in 3-D)."""
    if kind == "cubic":
        return "cubic"
    if kind in ("hex", "hcp"):
        return "hex"
    if kind == "glass":
        return "glass"
    raise ValueError(f"unknown lattice kind {kind!r} (use 'cubic', 'hex', 'hcp' or 'glass')")


def _cell_counts(lengths, number_density, aspect, atoms_per_cell):
    """Whole numbers of cells per axis for a box of the given edge lengths.

    Chooses, among counts within one of the ideal (real-valued) counts, the one
    minimising |N / N_target - 1| + 0.05 * (cell anisotropy), where the
    anisotropy is max/min - 1 of the cell edges relative to the ideal cell shape.
    """
    lengths = np.asarray(lengths, dtype=float)
    aspect = np.asarray(aspect, dtype=float)
    dim = len(lengths)
    target = number_density * np.prod(lengths)
    scale = (atoms_per_cell / (number_density * np.prod(aspect))) ** (1.0 / dim)
    ideal = lengths / (scale * aspect)
    choices = [range(max(1, int(np.floor(r)) - 1), int(np.ceil(r)) + 2) for r in ideal]
    best, best_score = None, np.inf
    for counts in product(*choices):
        counts = np.array(counts)
        edges = lengths / counts / aspect
        score = abs(atoms_per_cell * np.prod(counts) / target - 1.0) + 0.05 * (edges.max() / edges.min() - 1.0)
        if score < best_score:
            best, best_score = counts, score
    return best


def lattice(kind, n_per_unit, box, dimension, jitter=0.0, seed=0):
    """Regular lattice filling an axis-aligned box.

    Parameters
    ----------
    kind : 'cubic' (square lattice in 2-D) or 'hex' / 'hcp' (hexagonal close
        packing in 2-D, face-centred cubic in 3-D), or 'glass' (periodic glass
        tiles, see :func:`glass_fill`; ``jitter`` is ignored).
    n_per_unit : target particles per unit length, i.e. number density
        n_per_unit**dimension.
    box : sequence of (lo, hi) pairs; the first ``dimension`` are used.
    jitter : amplitude of a uniform random displacement in each coordinate, in
        units of the mean particle spacing (0 = none); deterministic via ``seed``.

    The box is filled with a whole number of cells along each axis (cell edges
    stretched slightly to fit), with every particle strictly inside, so equal
    boxes laid side by side, or a box spanning a periodic direction, tile
    without gaps or overlaps.  Returns an (N, 3) array (z = 0 in 2-D).
    """
    kind = _lattice_kind(kind)
    if kind == "glass":
        return glass_fill(n_per_unit, box, dimension, seed=seed)
    aspect, basis = _CELLS[(kind, dimension)]
    lo = np.array([b[0] for b in box[:dimension]], dtype=float)
    hi = np.array([b[1] for b in box[:dimension]], dtype=float)
    lengths = hi - lo
    counts = _cell_counts(lengths, float(n_per_unit) ** dimension, aspect, len(basis))
    edges = lengths / counts
    cells = np.indices(counts).reshape(dimension, -1).T
    frac = (cells[:, None, :] + np.asarray(basis)[None, :, :]).reshape(-1, dimension)
    pos = lo + frac * edges
    if jitter:
        spacing = (np.prod(lengths) / len(pos)) ** (1.0 / dimension)
        rng = np.random.default_rng(seed)
        pos = pos + jitter * spacing * rng.uniform(-1.0, 1.0, pos.shape)
    out = np.zeros((len(pos), 3))
    out[:, :dimension] = pos
    return out


# ---------------------------------------------------------------------------
# Glass
# ---------------------------------------------------------------------------

GLASS_VERSION = 2    # 2: in.glass, relaxed until the scatter converges
# particles of one glass tile aimed at (a tile is relaxed once and replicated)
GLASS_TILE_PARTICLES = {2: 2304, 3: 4096}


def cache_dir():
    """Directory of cached glass tiles: $SPHDI_CACHE, else out/cache/ of the
    repository this package lives in (created on demand)."""
    env = os.environ.get("SPHDI_CACHE")
    if env:
        return Path(env)
    return Path(__file__).resolve().parents[3] / "out" / "cache"


GLASS_SCRIPT = Path(__file__).resolve().parents[1] / "in.glass"


def glass_log_values(log_text):
    """The GLASS_SCATTER, GLASS_TIME and GLASS_CONVERGED lines of a relaxation
    log of ``in.glass``: (scatter, time in spacings / sound speed, converged)."""
    def value(name):
        return log_text.split(f"\n{name} ")[-1].split()[0]

    return float(value("GLASS_SCATTER")), float(value("GLASS_TIME")), value("GLASS_CONVERGED") == "1"


def _glass_key(n_particles, dimension, shape, seed, nngb, damping, check, tol, tmax):
    """Every parameter of a glass, normalised: the key of its cache file."""
    if dimension not in (2, 3):
        raise ValueError("dimension must be 2 or 3")
    n_particles = int(n_particles)
    if n_particles < 2:
        raise ValueError("a glass needs at least 2 particles")
    shape = np.ones(dimension) if shape is None else np.asarray(shape, dtype=float)[:dimension]
    shape = shape / np.prod(shape) ** (1.0 / dimension)
    return dict(version=GLASS_VERSION, n=n_particles, dimension=dimension,
                shape=[round(float(a), 9) for a in shape], seed=int(seed),
                nngb=float(nngb if nngb is not None else sph.default_nngb(dimension)),
                damping=float(damping), check=float(check), tol=float(tol), tmax=float(tmax))


def _glass_cache_file(key):
    """(name, path) of the cache file of the glass with this key."""
    digest = hashlib.sha1(json.dumps(key, sort_keys=True).encode()).hexdigest()[:16]
    name = f"glass_{key['dimension']}d_{key['n']}_{digest}"
    return name, cache_dir() / "glass" / f"{name}.npz"


def glass_relaxation(n_particles, dimension, shape=None, seed=0, nngb=None, damping=2.0,
                     check=20.0, tol=0.01, tmax=2000.0):
    """How the relaxation of :func:`glass` with these parameters ended (made and
    cached if needed): dict(scatter, time in spacings / sound speed, converged)."""
    glass(n_particles, dimension, shape, seed, nngb, damping, check, tol, tmax)
    key = _glass_key(n_particles, dimension, shape, seed, nngb, damping, check, tol, tmax)
    record = np.load(_glass_cache_file(key)[1])
    return dict(scatter=float(record["scatter"]), time=float(record["time"]),
                converged=bool(record["converged"]))


def glass(n_particles, dimension, shape=None, seed=0, nngb=None, damping=2.0, check=20.0,
          tol=0.01, tmax=2000.0, use_cache=True, workdir=None):
    """A periodic glass of ``n_particles`` in a box of the given ``shape``.

    Returns (N, dimension) fractional coordinates in [0, 1)^D: multiply by the
    edge lengths of any box with the proportions ``shape`` (default a cube /
    square) to place it there; the glass is periodic, so replicas tile space.

    Method: the LAMMPS input ``in.glass`` of this package (see doc/glass.md; the
    same script makes a glass without Python): uniformly random positions
    (``create_atoms random``, seed ``seed + 1``), then a damped isothermal run
    with the project's own SPH forces (``pair_style disph``, cubic kernel,
    ``nngb`` neighbors; 50 in 3-D, 20 in 2-D): gamma = 5/3, sound speed 1,
    ``fix viscous`` with a damping time of ``damping`` spacings / sound speed,
    internal energy held fixed (``energy fixed`` of pair disph, ``fix sph``).  Convergence criterion: every
    ``check`` spacings / sound speed the relative scatter of the SPH number
    density, sqrt(<n^2>/<n>^2 - 1), is compared with the previous one; the run
    stops when it fell by less than the fraction ``tol`` (or at ``tmax``).
    From ~0.5 at the random start the scatter reaches 0.0029 in 2-D (N = 4096
    and 16384, after 264 and 931 spacings / sound speed, 6 s and 63 s on one
    core) and 0.0035 / 0.0033 in 3-D (N = 4096 / 16384, after 81 / 161, 5 s /
    38 s); the scatter reached, the relaxation time and whether the criterion
    was met are kept in the cache file (``scatter``, ``time``, ``converged``;
    :func:`glass_relaxation`).

    The result is cached (``cache_dir()/glass/``, keyed by every parameter);
    the relaxation input script and log are kept beside it for reference.
    """
    key = _glass_key(n_particles, dimension, shape, seed, nngb, damping, check, tol, tmax)
    n_particles, shape, nngb = key["n"], np.array(key["shape"]), key["nngb"]
    relaxation = {k: key[k] for k in ("damping", "check", "tol", "tmax")}
    name, target = _glass_cache_file(key)
    directory = target.parent
    if use_cache and target.exists():
        return np.load(target)["frac"]

    # box with mean spacing 1 and the requested proportions
    lengths = shape * n_particles ** (1.0 / dimension)
    variables = dict(N=n_particles, dim=dimension, seed=int(seed) + 1, nngb=nngb,
                     Lx=float(lengths[0]), Ly=float(lengths[1]), Lz=float(lengths[2]) if dimension == 3 else 1.0,
                     out="glass.data", **relaxation)
    cmdargs = ["-log", "log.lammps", "-nocite", "-screen", "none"]
    for var, value in variables.items():
        cmdargs += ["-var", var, repr(float(value)) if isinstance(value, float) else str(value)]

    from .. import lammps as make_lammps
    from .. import lammps_data

    # a private run directory, so that concurrent processes making the same glass do not collide
    final_dir = Path(workdir) if workdir is not None else directory / name
    run_dir = final_dir if workdir is not None else directory / f"{name}.run{os.getpid()}"
    run_dir.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(GLASS_SCRIPT, run_dir / "in.glass")
    (run_dir / "command").write_text("lmp -in in.glass " + " ".join(cmdargs[5:]) + "\n")
    cwd = os.getcwd()
    os.chdir(run_dir)
    try:
        lmp = make_lammps(cmdargs=cmdargs)
        lmp.file("in.glass")
        lmp.close()
    finally:
        os.chdir(cwd)
    pos = lammps_data.read_data(run_dir / "glass.data")["x"][:, :dimension]
    frac = np.mod(pos / lengths, 1.0)
    frac[frac >= 1.0] = 0.0
    scatter, time, converged = glass_log_values((run_dir / "log.lammps").read_text())
    if use_cache:
        directory.mkdir(parents=True, exist_ok=True)
        tmp = directory / f"{name}.tmp{os.getpid()}.npz"
        np.savez(tmp, frac=frac, scatter=scatter, time=time, converged=converged, key=json.dumps(key))
        os.replace(tmp, target)
    if run_dir != final_dir:
        if final_dir.exists():
            shutil.rmtree(run_dir, ignore_errors=True)
        else:
            os.replace(run_dir, final_dir)
    return frac


def glass_tiles(lengths, number_density, dimension, tile_particles=None):
    """How a box of edge ``lengths`` is cut into identical glass tiles.

    Starting from one tile per axis, the axis with the longest tile edge is cut
    into one more piece until the tile holds at most 1.5 x ``tile_particles``
    (default :data:`GLASS_TILE_PARTICLES`).  Returns (counts per axis, tile edge
    lengths, particles per tile = round(number_density * tile volume)).
    """
    lengths = np.asarray(lengths, dtype=float)
    target = float(tile_particles or GLASS_TILE_PARTICLES[dimension]) / number_density
    counts = np.ones(dimension, dtype=int)
    while np.prod(lengths / counts) > 1.5 * target:
        counts[np.argmax(lengths / counts)] += 1
    edges = lengths / counts
    return counts, edges, max(2, int(round(number_density * np.prod(edges))))


def glass_fill(n_per_unit, box, dimension, seed=0, tile_particles=None):
    """Fill an axis-aligned box with replicas of one periodic glass tile.

    The drop-in alternative to :func:`lattice` (same arguments and return
    value): the box is cut into identical tiles (:func:`glass_tiles`), one
    glass of the tile's shape and particle count is made (or read from the
    cache) by :func:`glass`, and copied into every tile, so the box is periodic
    in its own right and boxes laid side by side tile without gaps.  The tile
    particle count is rounded, so the achieved density differs from
    ``n_per_unit**dimension`` by < 1 / (particles per tile).
    """
    lo = np.array([b[0] for b in box[:dimension]], dtype=float)
    hi = np.array([b[1] for b in box[:dimension]], dtype=float)
    lengths = hi - lo
    counts, edges, n_tile = glass_tiles(lengths, float(n_per_unit) ** dimension, dimension, tile_particles)
    frac = glass(n_tile, dimension, shape=edges, seed=seed)
    cells = np.indices(counts).reshape(dimension, -1).T
    pos = (lo + (cells[:, None, :] + frac[None, :, :]) * edges).reshape(-1, dimension)
    out = np.zeros((len(pos), 3))
    out[:, :dimension] = pos
    return out


def _wrap(x, box, dimension):
    """Wrap positions into the periodic box [lo, hi) in place and return them."""
    for d in range(dimension):
        lo, hi = box[d]
        x[:, d] = lo + np.mod(x[:, d] - lo, hi - lo)
        x[x[:, d] >= hi, d] -= hi - lo
    return x


def _box_with_z(box2, spacing_min):
    """Full 3-axis box for a 2-D scene: z extent +-half the smallest spacing."""
    half = 0.5 * float(spacing_min)
    return (tuple(map(float, box2[0])), tuple(map(float, box2[1])), (-half, half))


def _check_dimension(dimension):
    if dimension not in (2, 3):
        raise ValueError("dimension must be 2 or 3")


def _region_scene(regions, ref, box, dimension, gamma, lattice_kind, jitter, seed):
    """Fill regions with equal-mass lattices.

    ``regions``: list of dicts with keys name, boxes (list of boxes), n (particles
    per unit length), type, rho (nominal density), p (pressure).  ``ref`` is the
    index of the region whose nominal density fixes the particle mass.
    Returns (x, mass, u, rho, type, region_info) with x wrapped into ``box``.
    """
    pieces = []
    for k, reg in enumerate(regions):
        pos = np.concatenate([lattice(lattice_kind, reg["n"], b, dimension, jitter, seed + 7919 * k + j)
                              for j, b in enumerate(reg["boxes"])])
        volume = sum(np.prod([hi - lo for lo, hi in b[:dimension]]) for b in reg["boxes"])
        pieces.append((pos, volume))
    mass = regions[ref]["rho"] * pieces[ref][1] / len(pieces[ref][0])
    x, u, rho, ptype, info = [], [], [], [], []
    for reg, (pos, volume) in zip(regions, pieces):
        count = len(pos)
        rho_reg = mass * count / volume
        x.append(pos)
        rho.append(np.full(count, rho_reg))
        u.append(np.full(count, reg["p"] / ((gamma - 1.0) * rho_reg)))
        ptype.append(np.full(count, reg["type"], dtype=int))
        info.append({"name": reg["name"], "type": reg["type"], "count": count, "volume": volume,
                     "density_nominal": reg["rho"], "density": rho_reg,
                     "spacing": (volume / count) ** (1.0 / dimension)})
    x = _wrap(np.concatenate(x), box, dimension)
    return x, np.full(len(x), mass), np.concatenate(u), np.concatenate(rho), np.concatenate(ptype), info
