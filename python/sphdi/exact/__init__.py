"""Exact solutions the runs are measured against (pure numpy/scipy).

* :mod:`.riemann`: the Riemann problem of an ideal gas and the mirrored Sod tube.
* :mod:`.sedov`:   the Sedov-Taylor blast wave (Kamm & Timmes closed form).
* :mod:`.noh`:     the Noh implosion.

The cosmological solutions (Zel'dovich, linear growth) are in :mod:`sphdi.cosmology`.
"""
from . import noh, riemann, sedov

__all__ = ["noh", "riemann", "sedov"]
