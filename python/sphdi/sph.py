"""The SPH conventions the package shares with the plugin (pure numpy).

fix disph/h solves V_D (2h)^D n = NNGB for h (support 2h, V_D the volume of the
unit ball), with NNGB 50 in 3-D and 20 in 2-D unless told otherwise; the cubic
spline of pair disph is W(r, h) = sigma_D h^-D w(r/h), support r < 2h.
"""
import numpy as np


def default_nngb(dimension):
    """The neighbor number of fix disph/h the package uses when none is given."""
    return 50 if dimension == 3 else 20


def ball_volume(dimension):
    """V_D, the volume (2-D: area) of the unit ball."""
    return 4 * np.pi / 3 if dimension == 3 else np.pi


def smoothing_length(number_density, dimension, nngb=None):
    """h of a particle at the given number density: V_D (2h)^D n = nngb
    (``nngb`` None: :func:`default_nngb`)."""
    nngb = nngb or default_nngb(dimension)
    return 0.5 * (nngb / (ball_volume(dimension) * number_density)) ** (1 / dimension)


def cubic_w(s):
    """The cubic spline's shape w(s), s = r/h (zero for s >= 2)."""
    s = np.asarray(s, dtype=float)
    return np.where(s < 1.0, 1.0 - 1.5 * s**2 + 0.75 * s**3,
                    np.where(s < 2.0, 0.25 * (2.0 - s) ** 3, 0.0))


def cubic_sigma(dimension):
    """The normalisation sigma_D of the cubic spline (W = sigma_D h^-D w)."""
    return 1.0 / np.pi if dimension == 3 else 10.0 / (7.0 * np.pi)
