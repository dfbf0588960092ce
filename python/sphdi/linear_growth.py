"""Linear growth of a dark-matter-only box: the run and its analysis.

2LPT (or Zel'dovich) initial conditions from :mod:`sphdi.cosmo_scenes`, evolved with
``fix disph/cosmo`` + ``pair_style grav/long`` + ``kspace_style pppm`` alone (no SPH),
dark matter as the only type of ``atom_style hybrid sph charge``.  At each output
redshift the CIC power spectrum of the particles (``cosmo_scenes.cic_density`` and
``power_spectrum``) is divided by that of the initial conditions times the linear
growth (D(a)/D(a_i))^2 of :class:`sphdi.cosmology.Cosmology`: the ratio is 1 for the
modes that are still linear.  Comparing with the same realisation's initial spectrum
(rather than with the model P(k)) removes the cosmic variance of the few largest
modes, so the ratio measures the integrator, the comoving gravity and the mode
coupling only.

The modes of a particle lattice do not grow as those of the continuum: the force
on a lattice displaced by a plane wave of wavevector k is 4 pi G rho_mean M(k)
times the displacement, with the 3 x 3 matrix M(k) (the dynamical matrix) equal
to k k / k^2 only as k spacing -> 0 (Joyce, Marcos, Gabrielli, Baertschiger &
Sylos Labini 2005; Marcos et al. 2006).  :func:`lattice_dynamical_matrix`
measures M(k) for every k of the lattice from the forces of LAMMPS on a slightly
displaced lattice (the same pair style, PPPM and mesh as the run) and
:func:`lattice_growth_ratios` integrates the linear equation of motion of each
mode with it, u'' + (2 + dln H/dln a) u' = (3/2) Omega_m(a) M u in ln a, from the
initial conditions' displacement and velocity: the ratio P(k, a) / [P(k, a_i)
(D/D_i)^2] that the lattice gives in the linear regime, per bin.

``python -m sphdi linear-growth --n 64`` is the validation-size run (32^3 in the tests).
"""
import argparse
import dataclasses
import json
import math
import os

import numpy as np
from scipy.integrate import solve_ivp

from . import cosmo_scenes, lammps_data, units
from .cosmology import Cosmology
from .run import execute

# the default box: the fundamental mode k_f = 2 pi / 300 Mpc = 0.021 / Mpc has a linear
# Delta^2 = k^3 P / (2 pi^2) of 0.003 at z = 0; a 32^3 grid then resolves 7 Mpc/h
DEFAULT_BOX = 300.0
DEFAULT_Z_BEGIN = 49.0
DEFAULT_OUTPUTS = (9.0, 3.0, 1.0, 0.0)
MEASURE_MESH_PER_PARTICLE = 4    # the CIC mesh of the power spectra (growth_ratios)


def input_script(cosmology, box, n, z_begin, outputs, data_file="ics.data", softening=0.05, cutoff=2.5,
                 dlna=0.02, mesh_per_particle=2):
    """The LAMMPS input: read the ICs, gravity through grav/long + PPPM (softening and
    real-space cutoff in units of the mean spacing box/n, a mesh of mesh_per_particle n
    per axis), one fix disph/cosmo per output interval, a dump z<z>.dump of the
    positions at each output redshift."""
    spacing = box / n
    text = f"""# linear growth of a dark-matter-only box (python -m sphdi linear-growth)
units lj
atom_style hybrid sph charge
atom_modify map array
boundary p p p
read_data {data_file}
pair_style grav/long {units.G!r} {softening * spacing!r} {cutoff * spacing!r}
pair_coeff * *
pair_modify table 0
kspace_style pppm 1.0e-4
kspace_modify mesh {mesh_per_particle * n} {mesh_per_particle * n} {mesh_per_particle * n}
neighbor {0.3 * spacing!r} bin
neigh_modify every 1 delay 0 check yes
thermo 50
"""
    begin = z_begin
    for z in outputs:
        text += f"""
fix cosmo all disph/cosmo H0 {cosmology.H0!r} omega_m {cosmology.Omega_m!r} omega_lambda {cosmology.Omega_Lambda!r} &
    begin z {begin!r} end z {z!r} dlna {dlna!r}
run 1000000
write_dump all custom z{z:g}.dump id x y z modify format float %.12g
unfix cosmo
"""
        begin = z
    return text


def power_of(x, box, n_grid):
    """(k, P, mode count) of the CIC density of positions x on an n_grid^3 mesh."""
    return cosmo_scenes.power_spectrum(cosmo_scenes.cic_density(x, box, n_grid), box)


def growth_ratios(initial_x, frames, box, n_grid, cosmology, a_begin):
    """Per output (a, positions): P(k, a) / [P(k, a_i) (D(a)/D(a_i))^2] for every bin of
    the grid's power spectrum; returns k (1/Mpc), the mode counts and {a: ratios}.
    n_grid should be a few times the particles per axis: the CIC window of particles
    near the nodes of their initial grid is not the sinc^2 that power_spectrum divides
    out (with n_grid = n the initial power at 6 k_f is 11 % too high), on a mesh 4 times
    finer the difference is below 1 % up to n/4 k_f."""
    k, p0, count = power_of(initial_x, box, n_grid)
    d0 = float(cosmology.growth_factor(a_begin))
    ratios = {}
    for a, x in frames:
        _, p, _ = power_of(x, box, n_grid)
        ratios[a] = p / (p0 * (float(cosmology.growth_factor(a)) / d0) ** 2)
    return k, count, ratios


def run_linear_growth(out, n=32, box=DEFAULT_BOX, z_begin=DEFAULT_Z_BEGIN, outputs=DEFAULT_OUTPUTS,
                      cosmology=None, seed=1, lpt_order=2, nprocs=1, lattice=False, **script_options):
    """ICs, run and analysis in directory ``out``. Returns a dict: k (1/Mpc), mode
    counts, z of each output, the ratios (one row per output) and the wall time; also
    written as ``out/linear_growth.json``.  ``lattice``: also the ratios that linear
    theory gives on the particle lattice (:func:`lattice_growth_ratios`, key
    "lattice", the first bins), from the dynamical matrix measured in ``out/lattice``."""
    cosmology = cosmology or Cosmology()
    os.makedirs(out, exist_ok=True)
    scene, _ = cosmo_scenes.write_cosmo_ics(os.path.join(out, "ics"), box, n, z_begin, cosmology,
                                            gas=False, lpt_order=lpt_order, seed=seed)
    script = input_script(cosmology, box, n, z_begin, outputs, **script_options)
    with open(os.path.join(out, "in.linear_growth"), "w") as fh:
        fh.write(script)
    wall = execute("in.linear_growth", out, nprocs=nprocs)
    frames = []
    for z in outputs:
        snap = lammps_data.read_dump(os.path.join(out, f"z{z:g}.dump"))[-1]
        frames.append((1.0 / (1.0 + z), np.column_stack([snap["x"], snap["y"], snap["z"]])))
    k, count, ratios = growth_ratios(scene.x, frames, box, MEASURE_MESH_PER_PARTICLE * n, cosmology,
                                     1.0 / (1.0 + z_begin))
    result = dict(n=n, box=box, z_begin=z_begin, k=k.tolist(), modes=count.tolist(), z=list(outputs),
                  ratios=[ratios[a].tolist() for a, _ in frames], wall=wall)
    if lattice:
        matrix = lattice_dynamical_matrix(os.path.join(out, "lattice"), n, box, cosmology, **script_options)
        theory = lattice_growth_ratios(matrix, scene.meta["psi"], box, cosmology, 1.0 / (1.0 + z_begin),
                                       [a for a, _ in frames], nbins=min(8, n // 2 - 1))
        result["lattice"] = theory.tolist()
    with open(os.path.join(out, "linear_growth.json"), "w") as fh:
        json.dump(result, fh, indent=1)
    return result


def lattice_dynamical_matrix(out, n, box=DEFAULT_BOX, cosmology=None, amplitude=1e-5, seed=3, **script_options):
    """M_ab(k) of the n^3 simple-cubic lattice of the run (:func:`input_script`'s
    force field with ``script_options``): three force evaluations (LAMMPS ``run
    0`` in ``out``), each with a random displacement of ``amplitude`` spacings
    along one axis; by linearity and the lattice's inversion symmetry the Fourier
    modes of the forces are f_a(k) = m 4 pi G rho_mean M_ab(k) u_b(k) for every k.
    Returns a complex (3, 3, n, n, n) array over numpy's fftn layout (real up to
    the round-off and the second-order terms of the forces, about 1e-5 at the
    smallest k, more where the random u_b(k) happens to be small; M = k k / k^2 for a
    continuum)."""
    cosmology = cosmology or Cosmology()
    rng = np.random.default_rng(seed)
    lattice = cosmo_scenes.zeldovich_ics(box, n, DEFAULT_Z_BEGIN, cosmology, gas=False, lpt_order=1,
                                         linear_modes=np.zeros((n, n, n // 2 + 1), complex))
    q = lattice.meta["q"]
    norm = lattice.mass[0] * 4.0 * math.pi * units.G * cosmology.mean_matter_density
    matrix = np.zeros((3, 3, n, n, n), complex)
    for b in range(3):
        directory = os.path.join(out, f"axis{b}")
        os.makedirs(directory, exist_ok=True)
        u = np.zeros_like(q)
        u[:, b] = amplitude * box / n * rng.standard_normal(len(q))
        cosmo_scenes.write_comoving_data(os.path.join(directory, "ics.data"),
                                         dataclasses.replace(lattice, x=np.mod(q + u, box)),
                                         f"{n}^3 lattice displaced along axis {b} (sphdi.linear_growth)")
        script = input_script(cosmology, box, n, DEFAULT_Z_BEGIN, (), **script_options)
        script += "run 0\nwrite_dump all custom forces.dump id fx fy fz modify format float %.17g\n"
        with open(os.path.join(directory, "in.forces"), "w") as fh:
            fh.write(script)
        execute("in.forces", directory)
        frame = lammps_data.read_dump(os.path.join(directory, "forces.dump"))[-1]
        order = np.argsort(frame["id"])
        u_k = np.fft.fftn(u[:, b].reshape(n, n, n))
        for a, name in enumerate(("fx", "fy", "fz")):
            matrix[a, b] = np.fft.fftn(frame[name][order].reshape(n, n, n)) / (norm * u_k)
    return matrix


def _linear_growth_with(eigenvalues, cosmology, a_begin, a_out):
    """g(a) of u'' + (2 + dln E/dln a) u' = (3/2) Omega_m(a) eps u (' = d/dln a) for
    each eps, from g = 1, g' = f(a_begin) (the continuum growing mode's velocity,
    as the initial conditions have it); shape (len(a_out), len(eigenvalues))."""
    eps = np.ravel(eigenvalues)
    m = eps.size

    def rhs(s, y):
        a = math.exp(s)
        e2 = float(cosmology.E(a)) ** 2
        dlnE = (-3.0 * cosmology.Omega_m / a ** 3 - 2.0 * cosmology.Omega_k / a ** 2) / (2.0 * e2)
        omega_m = cosmology.Omega_m / (a ** 3 * e2)
        return np.concatenate([y[m:], -(2.0 + dlnE) * y[m:] + 1.5 * omega_m * eps * y[:m]])

    start = np.concatenate([np.ones(m), np.full(m, float(cosmology.growth_rate(a_begin)))])
    sol = solve_ivp(rhs, (math.log(a_begin), math.log(max(a_out))), start, t_eval=np.log(a_out),
                    method="DOP853", rtol=1e-10, atol=1e-12)
    return sol.y[:m].T


def lattice_growth_ratios(matrix, displacement, box, cosmology, a_begin, a_out, nbins=6):
    """The linear-theory P(k, a) / [P(k, a_i) (D(a)/D(a_i))^2] of the lattice whose
    :func:`lattice_dynamical_matrix` is ``matrix``, for the initial displacements
    ``displacement`` (N, 3; the initial conditions' meta["psi"], lattice order) and
    each a of ``a_out``: every mode's density k.u grows along the eigenvectors of
    M(k) with its eigenvalue's growth, and a bin of width k_f averages the modes
    with their initial power as weights, as the measured spectrum does.  Returns
    an array (len(a_out), nbins) for the bins around 1, 2, ... nbins k_f."""
    n = matrix.shape[-1]
    index = np.fft.fftfreq(n, 1.0 / n)
    kvec = np.stack(np.meshgrid(index, index, index, indexing="ij"), -1)
    kabs = np.sqrt((kvec ** 2).sum(-1))
    psi_k = np.stack([np.fft.fftn(displacement[:, c].reshape(n, n, n)) for c in range(3)], -1)
    weight = np.abs((kvec * psi_k).sum(-1)) ** 2
    chosen = (kabs > 0.5) & (kabs < nbins + 0.5)
    m = np.moveaxis(matrix[..., chosen].real, -1, 0)          # (modes, 3, 3)
    eigenvalues, vectors = np.linalg.eigh(0.5 * (m + np.swapaxes(m, 1, 2)))
    khat = kvec[chosen] / kabs[chosen][:, None]
    share = np.einsum("mi,mij->mj", khat, vectors) ** 2       # (k.v_j)^2 / k^2, sums to 1
    growth = _linear_growth_with(eigenvalues, cosmology, a_begin, a_out).reshape(len(a_out), -1, 3)
    d = np.array([float(cosmology.growth_factor(a)) for a in a_out]) / float(cosmology.growth_factor(a_begin))
    ratio = (np.einsum("mj,amj->am", share, growth) / d[:, None]) ** 2
    bins, w = np.rint(kabs[chosen]).astype(int), weight[chosen]
    return np.column_stack([(ratio[:, bins == b] * w[bins == b]).sum(1) / w[bins == b].sum()
                            for b in range(1, nbins + 1)])


def table(result, nbins=6, key="ratios"):
    """The ratios (or with ``key`` "lattice" the lattice theory's) of the first
    nbins bins as a markdown table (rows: z)."""
    kf = 2 * math.pi / result["box"]
    nbins = min(nbins, len(result[key][0]))
    head = "| z | " + " | ".join(f"k = {k / kf:.2f} k_f ({m:.0f} modes)" for k, m in
                                 zip(result["k"][:nbins], result["modes"][:nbins])) + " |"
    lines = [head, "| --- " * (nbins + 1) + "|"]
    for z, row in zip(result["z"], result[key]):
        lines.append(f"| {z:g} | " + " | ".join(f"{r:.4f}" for r in row[:nbins]) + " |")
    return "\n".join(lines)


def main(argv=None):
    """python -m sphdi linear-growth: the dark-matter box and its P(k) / D(a)^2 table."""
    parser = argparse.ArgumentParser(prog="python -m sphdi linear-growth",
                                     description="Linear growth of a dark-matter-only box (2LPT ICs, "
                                                 "fix disph/cosmo + grav/long + PPPM): P(k, a) / (P(k, a_i) "
                                                 "(D(a)/D(a_i))^2) per k bin and output redshift")
    cosmo_scenes.add_box_arguments(parser, 64, "particles per dimension", DEFAULT_BOX, "comoving box edge in Mpc",
                                   DEFAULT_Z_BEGIN, DEFAULT_OUTPUTS, "out/linear_growth")
    parser.add_argument("--lpt", type=int, default=2, choices=(1, 2))
    parser.add_argument("--dlna", type=float, default=0.02, help="largest step in ln a")
    parser.add_argument("--sigma8", type=float, default=Cosmology.sigma8,
                        help="amplitude of the spectrum (e.g. 0.01: every mode linear to z = 0)")
    parser.add_argument("--lattice", action="store_true",
                        help="also the linear theory of the particle lattice (its measured dynamical matrix)")
    args = parser.parse_args(argv)
    result = run_linear_growth(args.out, n=args.n, box=args.box, z_begin=args.z_begin, outputs=args.z,
                               seed=args.seed, lpt_order=args.lpt, nprocs=args.np, dlna=args.dlna,
                               cosmology=Cosmology(sigma8=args.sigma8), lattice=args.lattice)
    print(table(result))
    if args.lattice:
        print("linear theory on the particle lattice:")
        print(table(result, key="lattice"))
    print(f"wall time {result['wall']:.1f} s; {os.path.join(args.out, 'linear_growth.json')}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
