"""All initial conditions of SPH-DI (pure numpy), by kind:

* :mod:`.base`: :class:`Scene`, :func:`lattice`, :func:`glass` and the region fill.
* :mod:`.standard`: the standard tests (uniform, Sod, Kelvin-Helmholtz, square).
* :mod:`.extreme`: the stability envelope (Sedov, Noh, blob, high-contrast
  square, graded disc, glass box).
* :mod:`.evrard`: the Evrard collapse (self-gravity).

The cosmological boxes are built by :mod:`sphdi.cosmo_scenes`.

Every builder returns a :class:`Scene`.  Common conventions:

* All boxes are fully periodic (but the open one of the Evrard sphere).  2-D scenes have z = 0 for every particle and a
  thin z extent (+-half the smallest particle spacing) for the LAMMPS data file.
* Equal particle masses: density jumps are made by the lattice spacing, the
  dense spacing being the sparse one divided by (density ratio)^(1/D).
* Resolution ``n`` = particles per unit length (number density^(1/D)) in the
  region named in each builder.
* Particles sit on a relaxed periodic glass by default (``lattice_kind='glass'``:
  :func:`glass` tiles, made once with the project's own SPH forces and cached);
  ``'cubic'`` and ``'hex'``/``'hcp'`` lattices are options.  Cubic lattices are
  a poor start for shock tubes (the rarefaction plateau comes out wrong).
* Regions are axis-aligned boxes.  Each box is filled with a whole number of
  lattice cells (or glass tiles) along every axis (spacing slightly adjusted, see
  :func:`lattice`), so regions tile the periodic box without gaps or overlaps.
  Because cell counts are integers, the achieved density of a region can
  differ from the nominal one by up to about a percent: the particle mass is
  set so that the region named in the builder has exactly its nominal density,
  ``Scene.rho`` holds the achieved density of each region (mass * count /
  volume), and ``u = P / ((gamma - 1) rho)`` so the pressure is exactly the
  nominal one everywhere.  ``meta['regions']`` lists nominal and achieved
  densities.
* Ideal gas: P = (gamma - 1) rho u.
"""
from .base import (
                   GLASS_SCRIPT,
                   GLASS_TILE_PARTICLES,
                   GLASS_VERSION,
                   Scene,
                   cache_dir,
                   glass,
                   glass_fill,
                   glass_log_values,
                   glass_relaxation,
                   glass_tiles,
                   lattice,
)
from .evrard import evrard
from .extreme import blob, glass_box, graded_disc, noh, sedov, square_contrast
from .standard import KH_SLAB_THICKNESS, kelvin_helmholtz, sod, square, uniform

__all__ = ["GLASS_SCRIPT", "GLASS_TILE_PARTICLES", "GLASS_VERSION", "KH_SLAB_THICKNESS", "Scene", "blob", "cache_dir",
           "evrard", "glass", "glass_box", "glass_fill", "glass_log_values", "glass_relaxation", "glass_tiles",
           "graded_disc", "kelvin_helmholtz", "lattice", "noh", "sedov", "sod", "square", "square_contrast",
           "uniform"]
