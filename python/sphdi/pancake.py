"""The Zel'dovich pancake through LAMMPS (``python -m sphdi pancake``).

The standard test of cosmological hydrodynamics codes: Einstein-de Sitter, gas
only or gas and dark matter (``--dark-matter``: a baryon fraction of 0.16, the dark
matter on the gas lattice shifted by half a spacing), one plane wave along x in a
64 Mpc/h box whose caustic forms at z = 1,
from z = 100 with an initial temperature of 100 K, with self-gravity (as SWIFT's
and GADGET's versions of the test: ``pair_style hybrid/overlay disph ...
grav/long`` + ``kspace_style pppm``) and ``fix disph/cosmo``.  Before the
caustic the gas follows the Zel'dovich solution (density, peculiar velocity and
the adiabatic temperature); after it a pair of accretion shocks moves outwards
from the centre and the entropy of the central gas rises by many orders of
magnitude.

By concern: the scene is :func:`sphdi.cosmo_scenes.pancake`, the exact solution
:func:`sphdi.cosmology.zeldovich_plane_wave` and
:func:`sphdi.cosmology.adiabatic_temperature`, the metrics
:func:`sphdi.analysis.zeldovich_errors` and :func:`sphdi.analysis.pancake_shock`,
the figure :func:`sphdi.plots.pancake_profiles`, the snapshots
:mod:`sphdi.snapshots` (SWIFT layout, physical u, comoving rho).  This module
writes the LAMMPS input, runs it and measures its snapshots.
"""
import argparse
import dataclasses
import json
import os
import sys

import numpy as np

from . import analysis, cosmo_scenes, lammps_data, snapshots, units
from .cosmology import adiabatic_temperature, comoving_internal_energy, zeldovich_plane_wave
from .run import execute

REDSHIFTS = (3.0, 1.5, 0.0)
FORMULATIONS = ("disph", "ssph")
DARK_MATTER_BARYON_FRACTION = 0.16   # --dark-matter: Omega_b / Omega_m


@dataclasses.dataclass
class Options:
    """How the pancake is run: pair disph's viscosity (alpha, beta), switch and
    DISPH exponent, fix disph/h's neighbor number, the gravitational softening in
    lattice spacings, fix disph/cosmo's dlna and cfl, and the MPI ranks."""

    alpha: float = 1.0
    beta: float = 2.0
    switch: str = "none"
    exponent: float = 1.0
    neighbors: int = 100
    softening: float = 0.1
    dlna: float = 0.02
    cfl: float = 0.3
    nprocs: int = 1


def _num(value):
    return repr(float(value))


def input_script(scene, formulation, redshifts, options, data_file="pancake.data"):
    """The LAMMPS input of the pancake ``scene`` (written to ``data_file`` with the
    comoving energy, :func:`sphdi.cosmo_scenes.write_comoving_data`): one fix disph/cosmo per output
    redshift, a dump of every particle at each (dump.z<z>, u physical).  With dark
    matter (type 2) pair disph and fix disph/h act on the gas (type 1) only."""
    if formulation not in FORMULATIONS:
        raise ValueError(f"formulation must be one of {FORMULATIONS}, got {formulation!r}")
    meta = scene.meta
    spacing, n, m = meta["spacing"], meta["n"], meta["cross_section"]
    gamma = scene.gamma
    words = ("ssph " if formulation == "ssph" else "") + f"viscosity {_num(options.alpha)} {_num(options.beta)}"
    if options.switch != "none":
        words += f" switch {options.switch}"
    if options.exponent != 1.0 and formulation == "disph":
        words += f" exponent {_num(options.exponent)}"
    H0 = meta["cosmology"].H0
    dark_matter = "dark_matter" in meta["types"]
    gas = "gas" if dark_matter else "all"
    species = f"{n} x {m} x {m} gas" + (" and as many dark-matter" if dark_matter else "")
    softening = options.softening * spacing
    cutoff = max(2.0, 2.0 * options.softening) * spacing   # grav/long needs cutoff >= softening
    # the comoving u of pair disph is made physical for the dump (snapshots.py reads u physical):
    # u = u_c a^(-3(gamma-1)) with the Einstein-de Sitter a = (1.5 H0 t)^(2/3) (f_cosmo cannot be
    # read between runs)
    text = f"""# Zel'dovich pancake, {species} particles, {formulation} (python -m sphdi pancake)
units lj
atom_style hybrid sph charge
atom_modify map array
boundary p p p
read_data {data_file}
pair_style hybrid/overlay disph {words} grav/long {_num(units.G)} {_num(softening)} {_num(cutoff)}
pair_coeff {"1 1" if dark_matter else "* *"} disph {_num(gamma)}
pair_coeff * * grav/long
pair_modify table 0
kspace_style pppm 1.0e-4
kspace_modify mesh {2 * n} {2 * m} {2 * m}
# the collapsed pancake puts thousands of particles inside the gravity cutoff
neigh_modify one 20000 page 400000
{"group gas type 1" + chr(10) if dark_matter else ""}fix h {gas} disph/h {options.neighbors}
compute st all disph/atom h rho u
thermo 100
"""
    begin = meta["redshift"]
    for z in redshifts:
        steps = f"dlna {_num(options.dlna)} cfl {_num(options.cfl)}"
        text += f"""fix cosmo all disph/cosmo H0 {_num(H0)} begin z {_num(begin)} end z {_num(z)} {steps}
variable uphys atom c_st[3]*(1.5*{_num(H0)}*time)^{_num(-2.0 * (gamma - 1.0))}
run 1000000
write_dump all custom dump.z{z:g} id type x y z vx vy vz c_st[1] c_st[2] v_uphys modify format float %.17g &
    time yes colname c_st[1] h colname c_st[2] rho colname v_uphys u
print "PANCAKE z {z:g} step $(step) a $(f_cosmo:%.17g)"
unfix cosmo
"""
        begin = z
    return text


def run(scene, formulation, workdir, redshifts=REDSHIFTS, options=None):
    """Run the pancake and write one SWIFT-layout snapshot per redshift,
    ``pancake_<formulation>_n<n>_z<z>.hdf5`` (``pancake_dm_...`` with dark matter).
    Returns {z: snapshot frame} (the dump frames of
    :func:`sphdi.lammps_data.read_dump`, every particle in ID order, i.e. scene
    order) and the paths."""
    options = options or Options()
    os.makedirs(workdir, exist_ok=True)
    cosmo_scenes.write_comoving_data(os.path.join(workdir, "pancake.data"), scene,
                                     f"Zel'dovich pancake at z = {scene.meta['redshift']:g} (sphdi.pancake)")
    with open(os.path.join(workdir, "in.pancake"), "w") as fh:
        fh.write(input_script(scene, formulation, redshifts, options))
    wall = execute("in.pancake", workdir, options.nprocs)
    frames, paths = {}, []
    for z in redshifts:
        frame = lammps_data.read_dump(os.path.join(workdir, f"dump.z{z:g}"))[-1]
        order = np.argsort(frame["id"])
        frame = _rows(frame, order)
        masses = {int(t): float(scene.mass[scene.type == t][0]) for t in scene.meta["types"].values()}
        snap = snapshots.snapshot_from_dump(frame, masses, scene.meta["cosmology"],
                                            scale_factor=1.0 / (1.0 + z), gamma=scene.gamma,
                                            energy="physical")
        dark_matter = "dark_matter" in scene.meta["types"]
        snap.run_name = f"Zel'dovich pancake ({formulation}{', with dark matter' if dark_matter else ''}, SPH-DI)"
        path = os.path.join(workdir, f"pancake_{'dm_' if dark_matter else ''}{formulation}_n{scene.meta['n']}"
                                     f"_z{z:g}.hdf5")
        snapshots.write_snapshot(path, snap)
        frames[z], paths = frame, paths + [path]
    return frames, paths, wall


def exact(scene, a):
    """The exact solution at scale factor ``a`` at each particle's Lagrangian
    coordinate (ID order): x, v, the comoving gas density rho and T (meaningful
    for the gas particles), the velocity amplitude, and
    ``expanding``: where the physical velocity still grows along x,
    d(v_phys)/dx = H (1 + f psi'/(1 + psi')) > 0 with psi' = -(D/D_c) cos(kq)."""
    meta = scene.meta
    cosmology, k, centre = meta["cosmology"], meta["wavenumber"], meta["centre"]
    x, v, overdensity = zeldovich_plane_wave(meta["q"] - centre, a, meta["caustic_scale_factor"], k, cosmology)
    dpsi = 1.0 / overdensity - 1.0
    amplitude = float(np.max(np.abs(zeldovich_plane_wave(np.array([0.25 * 2 * np.pi / k]), a,
                                                         meta["caustic_scale_factor"], k, cosmology)[1])))
    gas_density = cosmology.mean_matter_density * cosmology.Omega_b / cosmology.Omega_m
    return {"x": x + centre, "v": v, "rho": gas_density * overdensity,
            "temperature": adiabatic_temperature(overdensity, a, meta["scale_factor"], meta["temperature"],
                                                 scene.gamma),
            "v_amplitude": amplitude, "expanding": 1.0 + cosmology.growth_rate(a) * dpsi * overdensity > 0.0}


def temperature(scene, frame):
    return units.temperature_from_internal_energy(frame["u"], scene.meta["mu"], scene.gamma)


def entropy(scene, frame, a):
    """A = P/rho^gamma = (gamma-1) u rho^(1-gamma), the same in physical and comoving
    variables: from the dump's physical u and comoving rho."""
    gamma = scene.gamma
    return (gamma - 1.0) * comoving_internal_energy(frame["u"], a, gamma) * frame["rho"] ** (1.0 - gamma)


def _rows(columns, select):
    """The rows ``select`` of every per-particle array of a frame (or of exact())."""
    return {k: (val[select] if isinstance(val, np.ndarray) and val.shape[:1] == select.shape else val)
            for k, val in columns.items()}


def gas_frame(scene, frame):
    """The gas particles of a frame of :func:`run` (all of it without dark matter)."""
    return _rows(frame, scene.type == scene.meta["types"]["gas"])


def measure(scene, frames):
    """The metrics of each snapshot: errors against the exact solution before the
    caustic (z > z_c; the expanding part is that whose whole kernel, 2h, is outside
    the physically converging centre), the shock and central entropy after it."""
    meta = scene.meta
    a_i, a_c = meta["scale_factor"], meta["caustic_scale_factor"]
    box, centre = meta["box_size"], meta["centre"]
    gas = scene.type == meta["types"]["gas"]
    initial_entropy = float(entropy(scene, {"u": scene.u[gas], "rho": scene.rho[gas]}, a_i)[0])
    out = {}
    for z, all_particles in frames.items():
        a = 1.0 / (1.0 + z)
        frame = _rows(all_particles, gas)
        if a < a_c:
            ex_all = exact(scene, a)
            ex = _rows(ex_all, gas)
            r = np.abs(np.mod(ex["x"] - centre + 0.5 * box, box) - 0.5 * box)
            converging = r[~ex["expanding"]].max() if (~ex["expanding"]).any() else -np.inf
            ex["expanding"] = r - 2.0 * frame["h"] > converging
            out[z] = analysis.zeldovich_errors(frame["x"], frame["vx"], frame["rho"], temperature(scene, frame),
                                               ex, box)
            if not gas.all():
                # the dark matter: positions and velocities against the same solution
                dx = np.mod(all_particles["x"][~gas] - ex_all["x"][~gas] + 0.5 * box, box) - 0.5 * box
                dv = np.abs(all_particles["vx"][~gas] - ex_all["v"][~gas]) / ex_all["v_amplitude"]
                out[z].update(dm_x_max=float(np.max(np.abs(dx))), dm_v_l1=float(np.mean(dv)),
                              dm_v_max=float(np.max(dv)))
        else:
            cold = adiabatic_temperature(1.0, a, a_i, meta["temperature"], scene.gamma)
            out[z] = analysis.pancake_shock(frame["x"], temperature(scene, frame), entropy(scene, frame, a), cold,
                                            initial_entropy, centre, box)
    return out


def campaign(resolutions, workdir, formulations=FORMULATIONS, redshifts=REDSHIFTS, cross_section=4,
             options=None, figure=None, baryon_fraction=1.0):
    """Every formulation at every resolution (particles along x): a record per run
    with its metrics; the figure of the finest resolution's profiles when asked.
    ``baryon_fraction`` < 1: gas and dark matter (:func:`sphdi.cosmo_scenes.pancake`)."""
    records, profiles = [], {}
    for n in resolutions:
        scene = cosmo_scenes.pancake(n=n, cross_section=cross_section, baryon_fraction=baryon_fraction)
        for formulation in formulations:
            frames, paths, wall = run(scene, formulation, os.path.join(workdir, f"{formulation}_n{n}"),
                                      redshifts, options)
            metrics = measure(scene, frames)
            records.append({"formulation": formulation, "n": n, "cross_section": cross_section,
                            "baryon_fraction": baryon_fraction, "wall": wall,
                            "options": dataclasses.asdict(options or Options()),
                            "snapshots": paths, "metrics": {f"{z:g}": m for z, m in metrics.items()}})
            if n == max(resolutions):
                profiles[formulation] = (scene, frames)
    if figure:
        from . import plots

        plots.pancake_profiles(profiles, figure)
    return records


def _report(records):
    lines = []
    for r in records:
        for z, m in r["metrics"].items():
            values = " ".join(f"{k} {v:.4g}" for k, v in m.items())
            lines.append(f"{r['formulation']} n {r['n']}x{r['cross_section']}x{r['cross_section']} z {z}: {values}")
    return "\n".join(lines)


def main(argv=None):
    """python -m sphdi pancake [--n 32 64 128] [--out DIR] [--figure PNG]"""
    parser = argparse.ArgumentParser(prog="python -m sphdi pancake", description=__doc__.split("\n\n")[0])
    parser.add_argument("--n", type=int, nargs="+", default=[64], help="particles along the wave (resolutions)")
    parser.add_argument("--cross-section", type=int, default=4, help="lattice rows across the wave (each way)")
    parser.add_argument("--formulation", nargs="+", default=list(FORMULATIONS), choices=FORMULATIONS)
    parser.add_argument("--viscosity", type=float, nargs=2, default=(1.0, 2.0), metavar=("ALPHA", "BETA"))
    parser.add_argument("--switch", default="none",
                        help="viscosity switch of pair disph: the words after its keyword switch "
                             "(none, balsara, mm97 or cd10 with sub-keywords, e.g. 'cd10 start 0')")
    parser.add_argument("--exponent", type=float, default=1.0, help="DISPH exponent k (formulation disph only)")
    parser.add_argument("--neighbors", type=int, default=Options.neighbors, help="fix disph/h neighbor number")
    parser.add_argument("--dark-matter", action="store_true",
                        help=f"gas and dark matter (baryon fraction {DARK_MATTER_BARYON_FRACTION}, the dark matter "
                             "on the lattice shifted by half a spacing) instead of gas only")
    parser.add_argument("--softening", type=float, default=Options.softening,
                        help="gravitational softening in lattice spacings")
    parser.add_argument("--np", type=int, default=1, help="MPI ranks")
    parser.add_argument("--out", default="out/pancake")
    parser.add_argument("--figure", help="PNG of the profiles at the finest resolution")
    args = parser.parse_args(argv)
    options = Options(alpha=args.viscosity[0], beta=args.viscosity[1], switch=args.switch, exponent=args.exponent,
                      neighbors=args.neighbors, softening=args.softening, nprocs=args.np)
    records = campaign(args.n, args.out, args.formulation, cross_section=args.cross_section, options=options,
                       figure=args.figure,
                       baryon_fraction=DARK_MATTER_BARYON_FRACTION if args.dark_matter else 1.0)
    print(_report(records))
    with open(os.path.join(args.out, "pancake.json"), "w") as fh:
        json.dump(records, fh, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
