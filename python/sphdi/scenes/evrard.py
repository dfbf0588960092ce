"""The Evrard (1988) collapse of a cold gas sphere (pure numpy): M = R = G = 1,
rho = M / (2 pi R^2 r), u = u0 G M / R, at rest, in an open box."""
import numpy as np

from .base import Scene

GAMMA = 5.0 / 3.0


def evrard(n=4000, radius=1.0, mass=1.0, u0=0.05, seed=1, box_half=4.0):
    """Evrard (1988) initial state: a sphere of radius R and mass M at rest with
    rho = M / (2 pi R^2 r) and u = u0 G M / R (G = 1), in the open box
    [-box_half, box_half)^3.

    A cubic lattice inside the unit ball (about n points) is stretched radially,
    r -> R (r/R)^(3/2), which turns its uniform density into the 1/r profile
    (enclosed mass M (r/R)^2).  ``meta`` holds radius, total_mass and the
    analytic energies e_thermal and e_potential."""
    rng = np.random.default_rng(seed)
    side = int(np.ceil((6.0 * n / np.pi) ** (1 / 3)))
    pts = (np.arange(side) + 0.5) / side * 2.0 - 1.0
    while True:
        g = np.stack(np.meshgrid(pts, pts, pts, indexing="ij"), -1).reshape(-1, 3)
        g = g + rng.uniform(-0.05, 0.05, g.shape) * (2.0 / side)   # break lattice symmetry
        r = np.sqrt((g**2).sum(-1))
        inside = g[r < 1.0]
        if len(inside) >= n or side > 1000:
            break
        side += 1
        pts = (np.arange(side) + 0.5) / side * 2.0 - 1.0
    r = np.sqrt((inside**2).sum(-1))
    x = inside * (r ** 0.5)[:, None] * radius          # r -> r^(3/2)
    rr = r ** 1.5 * radius
    count = len(x)
    rho = mass / (2 * np.pi * radius**2 * np.maximum(rr, 1e-3 * radius))
    meta = dict(name="evrard", radius=radius, total_mass=mass, e_thermal=u0 * mass**2 / radius,
                e_potential=-2.0 / 3.0 * mass**2 / radius)
    return Scene(x, np.zeros_like(x), np.full(count, mass / count), np.full(count, u0 * mass / radius), rho,
                 np.ones(count, dtype=int), ((-box_half, box_half),) * 3, 3, (False, False, False), GAMMA, meta)
