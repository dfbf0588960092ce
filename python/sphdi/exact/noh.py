"""The Noh (1987) implosion: a cold gas of density rho0 falling in at speed v0
onto the centre of a D-dimensional sphere; an accretion shock runs out at
(gamma - 1) v0 / 2, the gas behind it is at rest at density
rho0 ((gamma + 1)/(gamma - 1))^D, the infalling gas ahead of it is compressed
geometrically, rho0 (1 + v0 t / r)^(D - 1).
"""
import numpy as np


def profile(r, t, meta):
    """Density of the Noh solution at radii r and time t (dict rho, r_shock)."""
    dim, rho0, v0, gamma = meta["dimension"], meta["rho"], meta["v0"], meta["gamma"]
    r = np.asarray(r, dtype=float)
    rs = 0.5 * (gamma - 1.0) * v0 * t
    with np.errstate(divide="ignore"):
        pre = rho0 * (1.0 + v0 * t / np.maximum(r, 1e-300)) ** (dim - 1)
    post = rho0 * ((gamma + 1.0) / (gamma - 1.0)) ** dim
    return dict(rho=np.where(r < rs, post, pre), r_shock=rs)
