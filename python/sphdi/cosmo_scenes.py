"""Cosmological initial conditions: Lagrangian perturbation theory on grids.

:func:`linear_power` is the linear matter power spectrum of colossus (Diemer
2018, ApJS 239, 35): the Eisenstein & Hu (1998) transfer function with baryon
wiggles, normalised to sigma8, pure Python and quick to install; CAMB or CLASS
would add Boltzmann-code accuracy (sub-percent) at the cost of a compiled
package, which a Zel'dovich start at z ~ 50 from a few hundred particles per
dimension does not need.  colossus is set up *without* radiation so its growth
factor is that of :class:`sphdi.cosmology.Cosmology` (and of the integrator):
the spectrum at z = 0 is scaled back with :meth:`~sphdi.cosmology.Cosmology.growth_factor`.

:func:`zeldovich_ics` builds the displacement field on an N^3 grid with FFTs:
linear density delta(k) of a Gaussian random field with <|delta_k|^2> = P(k)/V
(or fixed amplitudes |delta_k|^2 = P(k)/V with random phases), the first-order
potential nabla^2 phi1 = delta, the second-order one nabla^2 phi2 =
sum_{i>j} (phi1,ii phi1,jj - phi1,ij^2) (Scoccimarro 1998), and

    x = q + D1 psi1 + D2 psi2,  psi1 = -grad phi1,  psi2 = grad phi2,
    v = a H (f1 D1 psi1 + f2 D2 psi2)                (peculiar velocity)

with D2 = -3/7 D1^2 Omega_m(a)^(-1/143) (``lpt_order=1`` is the Zel'dovich
approximation).  Dark matter sits on the grid points q = i L/N and gas on the
grid shifted by half a cell along every axis; the field at the shifted points is
the exact Fourier interpolation (a phase factor), so both species follow the
same total-matter displacement (baryons and dark matter are not given separate
transfer functions).  Particle masses split the mean matter density in
Omega_b : Omega_m - Omega_b.  The gas starts at a uniform temperature.

Conventions of the returned :class:`sphdi.scenes.Scene` (code units of
:mod:`sphdi.units`): comoving positions in [0, L), peculiar velocities, physical
specific internal energy u, rho = the comoving mean gas density (LAMMPS'
initial guess), types 1 = gas and 2 = dark matter (1 = dark matter when there
is no gas).
"""
import argparse
import dataclasses
import os

import numpy as np

from . import lammps_data, units
from .cosmology import Cosmology, comoving_internal_energy, zeldovich_plane_wave
from .scenes import Scene


def colossus_cosmology(cosmology):
    """The colossus cosmology object of ``cosmology`` (no radiation, see module doc)."""
    from colossus.cosmology import cosmology as cc

    params = dict(flat=cosmology.flat, H0=100.0 * cosmology.h, Om0=cosmology.Omega_m,
                  Ob0=max(cosmology.Omega_b, 1e-6), sigma8=cosmology.sigma8, ns=cosmology.n_s,
                  Tcmb0=cosmology.T_cmb, relspecies=False)
    if not cosmology.flat:
        params["Ode0"] = cosmology.Omega_Lambda
    return cc.setCosmology("sphdi", params=params, persistence="")


def linear_power(k, a, cosmology, model="eisenstein98"):
    """Linear matter power spectrum P(k) at scale factor ``a`` in Mpc^3, k in 1/Mpc
    (colossus works in h/Mpc and (Mpc/h)^3)."""
    col = colossus_cosmology(cosmology)
    h = cosmology.h
    k = np.asarray(k, float)
    p0 = np.zeros_like(k)
    pos = k > 0
    p0[pos] = col.matterPowerSpectrum(k[pos] / h, z=0.0, model=model) / h ** 3
    return p0 * (cosmology.growth_factor(a) / cosmology.growth_factor(1.0)) ** 2


def _wavevectors(n, box):
    """k along each axis for numpy's rfftn layout (last axis halved)."""
    kf = 2.0 * np.pi / box
    k_full = np.fft.fftfreq(n, d=1.0 / n) * kf
    k_half = np.fft.rfftfreq(n, d=1.0 / n) * kf
    kx, ky, kz = np.meshgrid(k_full, k_full, k_half, indexing="ij")
    nyquist = (np.abs(np.rint(kx / kf)) == n // 2) | (np.abs(np.rint(ky / kf)) == n // 2) \
        | (np.abs(np.rint(kz / kf)) == n // 2)
    return (kx, ky, kz), nyquist


def linear_density_modes(n, box, a, cosmology, seed=0, fixed_amplitude=False, power=None):
    """rfftn modes delta_k (numpy normalisation: delta(x) = irfftn(delta_k)) of the
    linear density at ``a``; Nyquist planes and k = 0 are zero.  ``power`` (a
    callable P(k), Mpc^3) replaces :func:`linear_power`."""
    rng = np.random.default_rng(seed)
    (kx, ky, kz), nyquist = _wavevectors(n, box)
    kk = np.sqrt(kx * kx + ky * ky + kz * kz)
    pk = power(kk) if power is not None else linear_power(kk, a, cosmology)
    # a real white-noise field keeps the Hermitian symmetry of the k = 0 and
    # Nyquist planes of the halved axis; <|W_k|^2> = n^3
    white = np.fft.rfftn(rng.standard_normal((n, n, n)))
    if fixed_amplitude:
        white = white / np.where(white == 0, 1.0, np.abs(white)) * np.sqrt(n ** 3)
    cell_volume = (box / n) ** 3
    modes = white * np.sqrt(pk / cell_volume)
    modes[nyquist] = 0.0
    modes[0, 0, 0] = 0.0
    return modes


def plane_wave_modes(n, amplitude, axis=0, wavenumber_index=1):
    """rfftn modes of delta = amplitude cos(k x_axis) on an n^3 grid, k =
    wavenumber_index 2 pi / L (the linear density of a Zel'dovich pancake whose
    caustic forms when D grows by 1/amplitude), for ``linear_modes``."""
    modes = np.zeros((n, n, n // 2 + 1), complex)
    for sign in (1, -1):
        index = [0, 0, 0]
        index[axis] = sign * wavenumber_index % n
        if axis == 2 and sign < 0:
            continue  # the halved axis stores k only; irfftn supplies -k as its conjugate
        modes[tuple(index)] = 0.5 * amplitude * n ** 3
    return modes


def lpt_displacements(modes, box, order=2):
    """psi1 = -grad phi1 and (order 2) psi2 = grad phi2 as rfftn modes, a list of
    3 arrays each (psi2 None for order 1)."""
    n = modes.shape[0]
    (kx, ky, kz), nyquist = _wavevectors(n, box)
    ks = (kx, ky, kz)
    k2 = kx * kx + ky * ky + kz * kz
    k2[0, 0, 0] = 1.0
    phi1 = -modes / k2                     # nabla^2 phi1 = delta
    psi1 = [-1j * k * phi1 for k in ks]
    if order == 1:
        return psi1, None
    if order != 2:
        raise ValueError(f"lpt_order must be 1 or 2, got {order}")
    d = {}
    for i in range(3):
        for j in range(i, 3):
            d[i, j] = np.fft.irfftn(-ks[i] * ks[j] * phi1, s=(n, n, n), axes=(0, 1, 2))
    source = d[0, 0] * d[1, 1] + d[0, 0] * d[2, 2] + d[1, 1] * d[2, 2] \
        - d[0, 1] ** 2 - d[0, 2] ** 2 - d[1, 2] ** 2
    source_k = np.fft.rfftn(source)
    source_k[nyquist] = 0.0
    phi2 = -source_k / k2
    phi2[0, 0, 0] = 0.0
    psi2 = [1j * k * phi2 for k in ks]
    return psi1, psi2


def _on_grid(field_k, box, shift):
    """The real field of rfftn modes at the grid points shifted by ``shift``
    (comoving length, all axes): exact Fourier interpolation."""
    n = field_k.shape[0]
    if shift:
        (kx, ky, kz), _ = _wavevectors(n, box)
        field_k = field_k * np.exp(1j * (kx + ky + kz) * shift)
    return np.fft.irfftn(field_k, s=(n, n, n), axes=(0, 1, 2)).ravel()


def default_gas_temperature(redshift, decoupling_redshift=150.0, t_cmb=2.7255):
    """Gas temperature at ``redshift`` (K): the CMB temperature before thermal
    decoupling, then adiabatic cooling T proportional to (1+z)^2."""
    z = float(redshift)
    if z >= decoupling_redshift:
        return t_cmb * (1.0 + z)
    return t_cmb * (1.0 + z) ** 2 / (1.0 + decoupling_redshift)


def zeldovich_ics(box, n, redshift, cosmology=None, gas=True, dark_matter=True, lpt_order=2, seed=0,
                  fixed_amplitude=False, temperature=None, mu=1.22, gamma=5.0 / 3.0, power=None,
                  linear_modes=None):
    """Gas and dark matter at ``redshift`` in a periodic box of comoving edge
    ``box`` Mpc with n^3 particles per species (``gas=False``: dark matter only;
    ``dark_matter=False``: gas only, carrying all the matter).

    Returns a :class:`sphdi.scenes.Scene` in code units (module doc) whose
    ``meta`` holds the cosmology, the scale factor, the Lagrangian grid
    positions ``q`` and displacements ``psi`` (N, 3) per particle, and the
    particle types of each species.  ``temperature`` (K) defaults to
    :func:`default_gas_temperature`; ``mu`` is the mean molecular weight.
    ``linear_modes`` (rfftn modes of the linear density at ``redshift``, as
    :func:`linear_density_modes` returns them) replaces the random field, e.g.
    by a single plane wave.
    """
    cosmology = cosmology or Cosmology()
    if n < 2 or n % 2:
        raise ValueError(f"n must be an even number >= 2, got {n}")
    if not box > 0:
        raise ValueError(f"box must be > 0 (comoving Mpc), got {box}")
    if not redshift > 0:
        raise ValueError(f"redshift must be > 0, got {redshift}")
    a = 1.0 / (1.0 + redshift)
    d1 = float(cosmology.growth_factor(a))
    f1 = float(cosmology.growth_rate(a))
    d2, f2 = cosmology.second_order_growth(a)
    aH = a * float(cosmology.hubble(a))
    modes = linear_density_modes(n, box, a, cosmology, seed, fixed_amplitude, power) if linear_modes is None \
        else np.asarray(linear_modes)
    # the modes are those at a: the displacement fields are per unit D1 (D2) at a
    psi1_k, psi2_k = lpt_displacements(modes / d1, box, lpt_order)
    if gas and dark_matter and cosmology.Omega_b <= 0:
        raise ValueError("gas and dark matter need Omega_b > 0")
    if not (gas or dark_matter):
        raise ValueError("gas=False and dark_matter=False: no particles")
    species = (["gas"] if gas else []) + (["dark_matter"] if dark_matter else [])
    matter_mass = cosmology.mean_matter_density * box ** 3 / n ** 3
    fb = (cosmology.Omega_b / cosmology.Omega_m if dark_matter else 1.0) if gas else 0.0
    cell = box / n
    grid = (np.indices((n, n, n)).reshape(3, -1).T + 0.0) * cell
    x, v, mass, u, rho, ptype, q_all, psi_all = [], [], [], [], [], [], [], []
    types = {}
    for t, name in enumerate(species, start=1):
        shift = 0.5 * cell if name == "gas" else 0.0
        q = grid + shift
        psi = np.column_stack([_on_grid(c, box, shift) for c in psi1_k]) * d1
        vel = f1 * psi
        if psi2_k is not None:
            psi2 = np.column_stack([_on_grid(c, box, shift) for c in psi2_k]) * d2
            psi = psi + psi2
            vel = vel + f2 * psi2
        x.append(np.mod(q + psi, box))
        v.append(aH * vel)
        m = matter_mass * (fb if name == "gas" else 1.0 - fb)
        mass.append(np.full(n ** 3, m))
        if name == "gas":
            T = default_gas_temperature(redshift, t_cmb=cosmology.T_cmb) if temperature is None else temperature
            u.append(np.full(n ** 3, units.internal_energy_from_temperature(T, mu, gamma)))
            rho.append(np.full(n ** 3, m * n ** 3 / box ** 3))
        else:
            u.append(np.zeros(n ** 3))
            rho.append(np.zeros(n ** 3))
        ptype.append(np.full(n ** 3, t))
        q_all.append(q)
        psi_all.append(psi)
        types[name] = t
    x = np.concatenate(x)
    x[x >= box] -= box  # mod can round up to box itself
    meta = {
        "name": "zeldovich" if lpt_order == 1 else "2lpt", "cosmology": cosmology, "scale_factor": a,
        "redshift": redshift, "n_per_species": n, "box_size": box, "types": types, "seed": seed,
        "lpt_order": lpt_order, "fixed_amplitude": fixed_amplitude, "mu": mu,
        "temperature": (default_gas_temperature(redshift, t_cmb=cosmology.T_cmb) if temperature is None
                        else temperature) if gas else None,
        "q": np.concatenate(q_all), "psi": np.concatenate(psi_all),
    }
    return Scene(x=x, v=np.concatenate(v), mass=np.concatenate(mass), u=np.concatenate(u),
                 rho=np.concatenate(rho), type=np.concatenate(ptype), box=((0.0, box),) * 3,
                 dimension=3, periodic=(True, True, True), gamma=gamma, meta=meta)


def pancake(n=64, cross_section=4, box=64.0, z_initial=100.0, z_caustic=1.0, temperature=100.0, h=1.0,
            mu=1.22, gamma=5.0 / 3.0, baryon_fraction=1.0):
    """The Zel'dovich pancake: one plane wave along x whose caustic forms at
    ``z_caustic``, at ``z_initial``, in an Einstein-de Sitter universe whose matter
    is gas only (``baryon_fraction`` 1, Omega_b = Omega_m = 1) or gas and dark
    matter (``baryon_fraction`` < 1, the gas carrying that fraction of the mass).

    ``n`` particles along x on a simple-cubic lattice (spacing box / n) and
    ``cross_section`` x ``cross_section`` rows across: a periodic box of
    ``box`` x (cross_section box / n)^2, lengths in Mpc with H0 = 100 h (box 64
    with h = 1 is the usual 64 Mpc/h).  The displacement and peculiar velocity
    are the exact solution of :func:`sphdi.cosmology.zeldovich_plane_wave` with
    the caustic at the centre q_c = box/2 (what :func:`plane_wave_modes` gives
    through :func:`zeldovich_ics` on an n^3 grid, which has too many particles for
    a one-dimensional test).  The gas starts isentropic, at ``temperature`` K at
    the mean density (T proportional to rho^(gamma-1)), so its entropy is uniform
    until a shock raises it.

    With dark matter, its particles (type 2) sit on the same lattice shifted by
    half a spacing along every axis (gas at the centres of the dark-matter cells)
    and carry the same plane-wave displacement and velocity at their own Lagrangian
    coordinate: before the caustic both species follow the Zel'dovich solution (the
    cold gas's pressure is negligible), the gas at its own mean density.

    Scene conventions as :func:`zeldovich_ics` (u physical, rho comoving, gas
    first); meta holds the Lagrangian coordinates q of every particle, the
    wavenumber, the scale factors and the cosmology for the exact solution."""
    if n < 8 or n % 2 or cross_section < 1:
        raise ValueError(f"pancake needs an even n >= 8 and cross_section >= 1, got n = {n}, "
                         f"cross_section = {cross_section}")
    if not 0.0 < baryon_fraction <= 1.0:
        raise ValueError(f"pancake needs 0 < baryon_fraction <= 1, got {baryon_fraction}")
    cosmology = Cosmology.einstein_de_sitter(h=h, Omega_b=baryon_fraction)
    spacing = box / n
    a_i, a_c = 1.0 / (1.0 + z_initial), 1.0 / (1.0 + z_caustic)
    k = 2.0 * np.pi / box
    lattice = np.indices((n, cross_section, cross_section)).reshape(3, -1).T * spacing
    species = [(1, lattice + 0.5 * spacing, baryon_fraction)]
    if baryon_fraction < 1.0:
        species.append((2, lattice, 1.0 - baryon_fraction))
    centre = 0.5 * box
    cell_mass = cosmology.mean_matter_density * spacing ** 3
    u_mean = units.internal_energy_from_temperature(temperature, mu, gamma)
    x, v, mass, u, rho, ptype = [], [], [], [], [], []
    for t, q, fraction in species:
        x_wave, v_wave, overdensity = zeldovich_plane_wave(q[:, 0] - centre, a_i, a_c, k, cosmology)
        x.append(q.copy())
        x[-1][:, 0] = np.mod(x_wave + centre, box)
        v.append(np.zeros_like(q))
        v[-1][:, 0] = v_wave
        mass.append(np.full(len(q), fraction * cell_mass))
        gas = t == 1
        u.append(u_mean * overdensity ** (gamma - 1.0) if gas else np.zeros(len(q)))
        rho.append(fraction * cosmology.mean_matter_density * overdensity if gas else np.zeros(len(q)))
        ptype.append(np.full(len(q), t))
    types = {"gas": 1, "dark_matter": 2} if baryon_fraction < 1.0 else {"gas": 1}
    meta = {"name": "pancake", "cosmology": cosmology, "scale_factor": a_i, "redshift": z_initial,
            "caustic_scale_factor": a_c, "wavenumber": k, "centre": centre,
            "q": np.concatenate([q[:, 0] for _, q, _ in species]),
            "temperature": temperature, "mu": mu, "n": n, "cross_section": cross_section, "spacing": spacing,
            "box_size": box, "types": types, "baryon_fraction": baryon_fraction}
    return Scene(x=np.concatenate(x), v=np.concatenate(v), mass=np.concatenate(mass), u=np.concatenate(u),
                 rho=np.concatenate(rho), type=np.concatenate(ptype),
                 box=((0.0, box), (0.0, cross_section * spacing), (0.0, cross_section * spacing)),
                 dimension=3, periodic=(True, True, True), gamma=gamma, meta=meta)


def cic_density(x, box, n, mass=None):
    """Cloud-in-cell density contrast rho/rho_mean - 1 of positions ``x`` (N, 3) on
    an n^3 periodic grid of edge ``box``."""
    x = np.asarray(x, float) / (box / n)
    w = np.ones(len(x)) if mass is None else np.asarray(mass, float)
    i0 = np.floor(x).astype(int)
    f = x - i0
    grid = np.zeros((n, n, n))
    for dx in (0, 1):
        wx = f[:, 0] if dx else 1.0 - f[:, 0]
        for dy in (0, 1):
            wy = f[:, 1] if dy else 1.0 - f[:, 1]
            for dz in (0, 1):
                wz = f[:, 2] if dz else 1.0 - f[:, 2]
                np.add.at(grid, ((i0[:, 0] + dx) % n, (i0[:, 1] + dy) % n, (i0[:, 2] + dz) % n),
                          w * wx * wy * wz)
    return grid / grid.mean() - 1.0


def power_spectrum(delta, box, bins=None, deconvolve_cic=True, model=None):
    """Spherically averaged P(k) (Mpc^3) of a density-contrast grid, k in 1/Mpc:
    returns (k_mean, P, number of modes) per bin of width the fundamental
    frequency (default: bins up to the Nyquist frequency), and with ``model``
    (a callable P(k)) also the model averaged over the same modes (the model
    at the mean k differs from it by percents in the sparse lowest bins).
    ``deconvolve_cic`` divides by the CIC window sinc^2 per axis (right for
    particles off the grid nodes, e.g. the half-cell shifted grid)."""
    n = delta.shape[0]
    modes = np.fft.rfftn(delta) / n ** 3
    (kx, ky, kz), _ = _wavevectors(n, box)
    kf = 2.0 * np.pi / box
    if deconvolve_cic:
        window = (np.sinc(kx / kf / n) * np.sinc(ky / kf / n) * np.sinc(kz / kf / n)) ** 2
        modes = modes / window
    kk = np.sqrt(kx * kx + ky * ky + kz * kz)
    pk = np.abs(modes) ** 2 * box ** 3
    # modes of the halved axis other than its 0 and Nyquist planes stand for two
    weight = np.where((kz == 0) | (np.abs(np.rint(kz / kf)) == n // 2), 1.0, 2.0)
    if bins is None:
        bins = (np.arange(n // 2) + 0.5) * kf
    idx = np.digitize(kk.ravel(), bins)
    count = np.bincount(idx, weights=weight.ravel(), minlength=len(bins) + 1)[1:len(bins)]
    ksum = np.bincount(idx, weights=(weight * kk).ravel(), minlength=len(bins) + 1)[1:len(bins)]
    psum = np.bincount(idx, weights=(weight * pk).ravel(), minlength=len(bins) + 1)[1:len(bins)]
    good = count > 0
    result = (ksum[good] / count[good], psum[good] / count[good], count[good])
    if model is None:
        return result
    msum = np.bincount(idx, weights=(weight * model(kk)).ravel(), minlength=len(bins) + 1)[1:len(bins)]
    return result + (msum[good] / count[good],)


def write_comoving_data(path, scene, title, atom_style="hybrid sph charge"):
    """``scene`` (physical u, at scale factor ``scene.meta["scale_factor"]``) as a
    LAMMPS data file for fix disph/cosmo, whose esph is m u_c with the comoving
    u_c = a^(3(gamma-1)) u (:func:`sphdi.cosmology.comoving_internal_energy`)."""
    u_c = comoving_internal_energy(scene.u, scene.meta["scale_factor"], scene.gamma)
    lammps_data.write_data(path, dataclasses.replace(scene, u=u_c), atom_style=atom_style,
                           title=f"{title}; esph = m u_c, u_c = a^(3(gamma-1)) u")


def write_cosmo_ics(prefix, box, n, redshift, cosmology=None, atom_style="hybrid sph charge", **kwargs):
    """:func:`zeldovich_ics` written as ``<prefix>.data`` (LAMMPS data file),
    ``<prefix>.hdf5`` (SWIFT snapshot layout, for swiftsimio, yt, pynbody) and
    ``<prefix>.gadget.hdf5`` (GADGET IC layout, for GADGET, AREPO or SWIFT runs
    from the same particles); returns the scene and the three paths."""
    from . import snapshots

    scene = zeldovich_ics(box, n, redshift, cosmology, **kwargs)
    c, meta = scene.meta["cosmology"], scene.meta
    directory = os.path.dirname(os.path.abspath(prefix))
    os.makedirs(directory, exist_ok=True)
    types = ", ".join(f"type {t} = {name}" for name, t in meta["types"].items())
    write_comoving_data(
        f"{prefix}.data", scene, atom_style=atom_style,
        title=f"{meta['name']} ICs at z = {redshift:g}, {n}^3 per species, box {box:g} Mpc comoving, {types}; "
              f"Omega_m {c.Omega_m:g} Omega_b {c.Omega_b:g} Omega_Lambda {c.Omega_Lambda:g} h {c.h:g} "
              f"sigma8 {c.sigma8:g} (python -m sphdi cosmo-ics)")
    gas_types = (meta["types"]["gas"],) if "gas" in meta["types"] else ()
    snap = snapshots.snapshot_from_scene(scene, meta["scale_factor"], c, gas_types=gas_types)
    snap.run_name = f"{meta['name']} ICs (SPH-DI)"
    snapshots.write_snapshot(f"{prefix}.hdf5", snap)
    snapshots.write_gadget(f"{prefix}.gadget.hdf5", snap)
    return scene, [f"{prefix}.data", f"{prefix}.hdf5", f"{prefix}.gadget.hdf5"]


def add_box_arguments(parser, n, n_help, box, box_help, z_begin, outputs, out):
    """The options of a command that runs a box from :func:`write_cosmo_ics`: --n
    particles per dimension, --box edge, --z-begin start and --z output
    redshifts, --seed, --np MPI ranks and --out directory (with these defaults)."""
    parser.add_argument("--n", type=int, default=n, help=f"{n_help} (default {n})")
    parser.add_argument("--box", type=float, default=box, help=box_help)
    parser.add_argument("--z-begin", type=float, default=z_begin)
    parser.add_argument("--z", type=float, nargs="+", default=list(outputs), help="output redshifts")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--np", type=int, default=1, help="MPI ranks")
    parser.add_argument("--out", default=out)


def main(argv=None):
    """python -m sphdi cosmo-ics: write Zel'dovich/2LPT initial conditions."""
    parser = argparse.ArgumentParser(prog="python -m sphdi cosmo-ics",
                                     description="Cosmological initial conditions (Zel'dovich / 2LPT) as a "
                                                 "LAMMPS data file and HDF5 files in the SWIFT and GADGET layouts")
    parser.add_argument("-o", "--output", required=True,
                        help="prefix: writes PREFIX.data, PREFIX.hdf5 and PREFIX.gadget.hdf5")
    parser.add_argument("--box", type=float, required=True, help="comoving box edge in Mpc (no h)")
    parser.add_argument("--n", type=int, required=True, help="particles per dimension per species (even)")
    parser.add_argument("--z", type=float, required=True, help="starting redshift")
    defaults = Cosmology()
    parser.add_argument("--omega-m", type=float, default=defaults.Omega_m)
    parser.add_argument("--omega-b", type=float, default=defaults.Omega_b,
                        help="baryon density; the gas mass fraction is omega_b / omega_m")
    parser.add_argument("--omega-lambda", type=float, help="default 1 - omega_m (flat)")
    parser.add_argument("--h", type=float, default=defaults.h)
    parser.add_argument("--sigma8", type=float, default=defaults.sigma8)
    parser.add_argument("--ns", type=float, default=defaults.n_s)
    parser.add_argument("--lpt", type=int, default=2, choices=(1, 2), help="1: Zel'dovich, 2: 2LPT (default)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--fixed-amplitude", action="store_true", help="|delta_k|^2 = P(k)/V, random phases")
    species = parser.add_mutually_exclusive_group()
    species.add_argument("--dark-matter-only", action="store_true")
    species.add_argument("--gas-only", action="store_true", help="gas carrying all the matter (no dark matter)")
    parser.add_argument("--temperature", type=float, help="initial gas temperature in K")
    parser.add_argument("--atom-style", default="hybrid sph charge", choices=lammps_data.ATOM_STYLES)
    args = parser.parse_args(argv)
    omega_lambda = 1.0 - args.omega_m if args.omega_lambda is None else args.omega_lambda
    cosmo = Cosmology(Omega_m=args.omega_m, Omega_Lambda=omega_lambda, h=args.h, Omega_b=args.omega_b,
                      sigma8=args.sigma8, n_s=args.ns)
    scene, paths = write_cosmo_ics(args.output, args.box, args.n, args.z, cosmo, atom_style=args.atom_style,
                                   gas=not args.dark_matter_only, dark_matter=not args.gas_only,
                                   lpt_order=args.lpt, seed=args.seed,
                                   fixed_amplitude=args.fixed_amplitude, temperature=args.temperature)
    for path in paths:
        print(path)
    masses = ", ".join(f"type {t} ({name}) mass {scene.mass[scene.type == t][0]:.6g}"
                       for name, t in scene.meta["types"].items())
    print(f"{scene.n} particles, {masses} (1e10 Msun); G = {units.G:.7g}, H0 = {cosmo.H0:.6g} in code units")
    return 0
