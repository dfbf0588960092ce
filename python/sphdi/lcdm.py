"""A small flat Lambda-CDM box with gas and dark matter (``python -m sphdi lcdm``).

2 x n^3 particles from 2LPT initial conditions (:func:`sphdi.cosmo_scenes.write_cosmo_ics`:
dark matter on the grid, gas on the grid offset by half a cell, masses in the ratio
Omega_b : Omega_m - Omega_b, the gas at :func:`~sphdi.cosmo_scenes.default_gas_temperature`),
from z = 49 to z = 0 in one LAMMPS input without intervention: DISPH or SSPH
(``pair_style hybrid/overlay disph ... grav/long``, ``fix disph/h`` on the gas),
PPPM gravity on all particles, ``fix disph/cosmo`` with its dlna, cfl and accel limits.

The default box, 50 Mpc/h: its fundamental mode k_f = 0.126 h/Mpc has a linear
Delta^2 of 0.42 at z = 0, below 1, so the power missing beyond the box does not
dominate the clustering (1.0 for 25 Mpc/h), while its mean spacing at 32^3, 1.56
Mpc/h, is well below the nonlinear scale: halos of 1e13-1e14 Msun have 25-250
particles per species (100 Mpc/h would resolve only the rarest halos at 32^3).  The softening
is one mean spacing (Newtonian beyond it; Plummer-equivalent 0.36 spacing): with
much less the two offset grids couple at the grid scale (doc/cosmology.md).

Measured on the run (:func:`sphdi.analysis.layzer_irvine`): the cosmic energy
equation from the per-step energies that the input prints (``li.txt``); the wall
time split into hydrodynamics, short-range gravity and PPPM from the LAMMPS log
(:func:`timing`); SWIFT-layout snapshots ``lcdm_<formulation>_n<n>_z<z>.hdf5``
(:mod:`sphdi.snapshots`, gas Temperatures with mu = 1.22).
"""
import argparse
import dataclasses
import json
import os
import re

import numpy as np

from . import analysis, cosmo_scenes, lammps_data, snapshots, units
from .cosmology import Cosmology
from .run import execute

DEFAULT_BOX_MPC_H = 50.0
DEFAULT_Z_BEGIN = 49.0
DEFAULT_OUTPUTS = (3.0, 1.0, 0.0)
FORMULATIONS = ("disph", "ssph")
ENERGY_FILE = "li.txt"
# the columns of that file: step, time, a, the energies and the box volume
ENERGY_LINE = " ".join(f"$({v}:%.17g)" if v != "step" else "$(step)"
                       for v in ("step", "time", "f_cosmo", "ke", "c_egas", "ecoul", "elong", "c_pdisph", "vol"))
ENERGY_COLUMNS = ("step", "time", "a", "K", "E_gas", "W_pair", "W_kspace", "P_disph", "volume")


@dataclasses.dataclass
class Options:
    """How the box is run: viscosity (alpha, beta), fix disph/h's neighbor number,
    fix disph/cosmo's dlna, cfl and accel, gravity's softening and real-space cutoff
    in mean spacings, the PPPM accuracy and mesh per particle per axis, MPI ranks,
    and more pair disph keywords (``pair_extra``, e.g. "exponent auto 100")."""

    alpha: float = 1.0
    beta: float = 2.0
    neighbors: int = 50
    dlna: float = 0.02
    cfl: float = 0.3
    accel: float = 0.2
    softening: float = 1.0
    cutoff: float = 2.0
    pppm_accuracy: float = 1e-4
    mesh_per_particle: int = 2
    nprocs: int = 1
    pair_extra: str = ""


def _num(value):
    return repr(float(value))


def input_script(scene, formulation, outputs, options, data_file="ics.data"):
    """The LAMMPS input: ``scene`` (:func:`sphdi.cosmo_scenes.zeldovich_ics`, written to
    ``data_file``) from its redshift through every redshift of ``outputs``, one fix
    disph/cosmo per interval and a dump ``dump.z<z>`` of every particle at each (u
    physical); every step appends step, time, a, K, sum esph, the pair and kspace
    gravitational energies, pair disph's pressure and the volume to li.txt."""
    if formulation not in FORMULATIONS:
        raise ValueError(f"formulation must be one of {FORMULATIONS}, got {formulation!r}")
    meta, c = scene.meta, scene.meta["cosmology"]
    n, box, gamma = meta["n_per_species"], meta["box_size"], scene.gamma
    spacing = box / n
    words = ("ssph " if formulation == "ssph" else "") + f"viscosity {_num(options.alpha)} {_num(options.beta)}"
    if options.pair_extra:
        words += " " + options.pair_extra
    pair_style = (f"pair_style hybrid/overlay disph {words} grav/long {_num(units.G)} "
                  f"{_num(options.softening * spacing)} {_num(options.cutoff * spacing)}")
    mesh = options.mesh_per_particle * n
    gas, dm = meta["types"]["gas"], meta["types"]["dark_matter"]
    text = f"""# flat Lambda-CDM, 2 x {n}^3 gas + dark matter, {box:.6g} Mpc, {formulation} (python -m sphdi lcdm)
units lj
atom_style hybrid sph charge
atom_modify map array
boundary p p p
read_data {data_file}
group gas type {gas}
group dm type {dm}
{pair_style}
pair_coeff * * grav/long
pair_coeff {gas} {gas} disph {_num(gamma)}
pair_modify table 0
kspace_style pppm {options.pppm_accuracy!r}
kspace_modify mesh {mesh} {mesh} {mesh}
neighbor {_num(0.3 * spacing)} bin
# halos put hundreds of particles inside the gravity cutoff
neigh_modify every 1 delay 0 check yes one 20000 page 400000
fix h gas disph/h {options.neighbors}
compute st gas disph/atom h rho u
compute esph all property/atom esph
compute egas all reduce sum c_esph
# pair disph's virial (its pressure with temp NULL): the viscous part enters the energy equation
compute pdisph all pressure NULL pair/hybrid disph
thermo_style custom step time dt ke evdwl ecoul elong
thermo_modify norm no
thermo 100
"""
    begin = meta["redshift"]
    eps = 3.0 * (gamma - 1.0)
    for z in outputs:
        text += f"""
fix cosmo all disph/cosmo H0 {_num(c.H0)} omega_m {_num(c.Omega_m)} omega_lambda {_num(c.Omega_Lambda)} &
    begin z {_num(begin)} end z {_num(z)} dlna {_num(options.dlna)} cfl {_num(options.cfl)} accel {_num(options.accel)}
# the energies of the cosmic energy equation after every step (sphdi.analysis.layzer_irvine),
# defined after fix cosmo, whose end of step moves a to the end of the step
fix li all print 1 "{ENERGY_LINE}" append {ENERGY_FILE} screen no
run 1000000
variable uphys atom c_st[3]*{_num(1.0 + z)}^{_num(eps)}
write_dump all custom dump.z{z:g} id type x y z vx vy vz c_st[1] c_st[2] v_uphys modify format float %.17g &
    time yes colname c_st[1] h colname c_st[2] rho colname v_uphys u
print "LCDM z {z:g} step $(step) a $(f_cosmo:%.17g) h_list $(f_h[8]:%.9g) h_solve $(f_h[9]:%.9g)"
unfix li
unfix cosmo
"""
        begin = z
    return text


_LOOP = re.compile(r"^Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps")
_CPU = re.compile(r"^([0-9.]+)% CPU use with")
_SECTION = re.compile(r"^(Pair|Kspace|Neigh|Comm|Output|Modify|Other)\s+\|(.*)$")
_GRAV = re.compile(r"^Pair grav/long: ([0-9.eE+-]+) s in (\d+) short-range")
_H = re.compile(r"^LCDM z \S+ step \d+ a \S+ h_list (\S+) h_solve (\S+)")


def timing(log_text, n_particles):
    """The wall time of the runs of a log, summed, and its split per step and per
    particle-step: hydro = pair disph (LAMMPS' Pair section minus grav/long's own
    time) + fix disph/h (its list and solve seconds), short-range gravity =
    grav/long, PPPM = Kspace, rest = the loop time minus those three.  The parts
    are given in wall time and in CPU time: each run's wall times times its "% CPU
    use" (on a machine shared with other jobs the wall time of a section is
    mostly waiting; the CPU share is taken as the same for every section of a run)."""
    runs, current = [], None
    for line in log_text.splitlines():
        if m := _LOOP.match(line):
            current = dict(loop=float(m.group(1)), steps=int(m.group(3)), cpu=1.0, Pair=0.0, Kspace=0.0,
                           grav=0.0, h=0.0)
            runs.append(current)
        elif current is None:
            continue
        elif m := _CPU.match(line):
            current["cpu"] = float(m.group(1)) / 100.0
        elif m := _SECTION.match(line):
            if m.group(1) in ("Pair", "Kspace"):
                current[m.group(1)] = float(m.group(2).split("|")[1])   # the average over ranks
        elif m := _GRAV.match(line):
            current["grav"] = float(m.group(1))
        elif m := _H.match(line):
            current["h"] = float(m.group(1)) + float(m.group(2))
    steps = max(sum(r["steps"] for r in runs), 1)
    result = dict(steps=steps, loop_seconds=sum(r["loop"] for r in runs),
                  cpu_seconds=sum(r["loop"] * r["cpu"] for r in runs))
    for kind, weight in (("wall", lambda r: 1.0), ("cpu", lambda r: r["cpu"])):
        parts = {"hydro": sum(weight(r) * (r["Pair"] - r["grav"] + r["h"]) for r in runs),
                 "gravity_short": sum(weight(r) * r["grav"] for r in runs),
                 "pppm": sum(weight(r) * r["Kspace"] for r in runs)}
        parts["rest"] = sum(weight(r) * r["loop"] for r in runs) - sum(parts.values())
        result[f"{kind}_per_step_ms"] = {k: 1e3 * v / steps for k, v in parts.items()}
        result[f"{kind}_per_particle_step_us"] = {k: 1e6 * v / (steps * n_particles) for k, v in parts.items()}
    return result


def read_energies(path):
    """The rows of li.txt as a dict of arrays (ENERGY_COLUMNS), one row per step
    (a step printed twice, at the end of one run and the setup of the next, once)."""
    data = np.loadtxt(path, ndmin=2)
    _, first = np.unique(data[:, 0], return_index=True)
    data = data[np.sort(first)]
    return {name: data[:, k] for k, name in enumerate(ENERGY_COLUMNS)}


def run(out, n=32, formulation="disph", box=None, z_begin=DEFAULT_Z_BEGIN, outputs=DEFAULT_OUTPUTS,
        cosmology=None, seed=1, options=None):
    """ICs, run and measurements in directory ``out``; returns a dict (also
    ``out/lcdm.json``): the Layzer-Irvine record, the timing split, the clustering
    per output and the snapshot paths."""
    options = options or Options()
    cosmology = cosmology or Cosmology()
    box = DEFAULT_BOX_MPC_H / cosmology.h if box is None else box
    os.makedirs(out, exist_ok=True)
    scene, _ = cosmo_scenes.write_cosmo_ics(os.path.join(out, "ics"), box, n, z_begin, cosmology, seed=seed)
    energy_path = os.path.join(out, ENERGY_FILE)
    if os.path.exists(energy_path):
        os.remove(energy_path)
    with open(os.path.join(out, "in.lcdm"), "w") as fh:
        fh.write(input_script(scene, formulation, outputs, options))
    wall = execute("in.lcdm", out, options.nprocs)
    with open(os.path.join(out, "log.lammps")) as fh:
        log_text = fh.read()
    energies = read_energies(energy_path)
    li = analysis.layzer_irvine(energies["a"], energies["K"], energies["E_gas"],
                                energies["W_pair"] + energies["W_kspace"], scene.gamma,
                                pair_virial=3.0 * energies["P_disph"] * energies["volume"])
    masses = {t: float(scene.mass[scene.type == t][0]) for t in scene.meta["types"].values()}
    # the clustering on a mesh of 2 mean spacings: the modes near the particle Nyquist
    # frequency grow slower than linear theory (doc/cosmology.md, linear growth)
    paths, clustering, mesh = [], {}, n // 2
    initial = snapshots.snapshot_from_scene(scene, scene.meta["scale_factor"], cosmology)
    clustering[z_begin] = analysis.clustering(initial, mesh)
    for z in outputs:
        frame = lammps_data.read_dump(os.path.join(out, f"dump.z{z:g}"))[-1]
        snap = snapshots.snapshot_from_dump(frame, masses, cosmology, scale_factor=1.0 / (1.0 + z),
                                            gamma=scene.gamma, energy="physical")
        snap.run_name = f"Lambda-CDM gas + dark matter ({formulation}, SPH-DI)"
        path = os.path.join(out, f"lcdm_{formulation}_n{n}_z{z:g}.hdf5")
        snapshots.write_snapshot(path, snap)
        paths.append(path)
        clustering[z] = analysis.clustering(snap, mesh)
    result = dict(n=n, box=box, formulation=formulation, z_begin=z_begin, outputs=list(outputs), masses=masses,
                  options=dataclasses.asdict(options), wall=wall, snapshots=paths,
                  layzer_irvine={k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in li.items()},
                  timing=timing(log_text, scene.n), clustering={f"{z:g}": v for z, v in clustering.items()})
    with open(os.path.join(out, "lcdm.json"), "w") as fh:
        json.dump(result, fh, indent=1)
    return result


def summary(result):
    """A few lines of text: the energy equation, the clustering, the timing split."""
    li, t = result["layzer_irvine"], result["timing"]
    lines = [f"{result['formulation']} 2 x {result['n']}^3, box {result['box']:.4g} Mpc, {t['steps']} steps, "
             f"wall {result['wall']:.1f} s",
             f"Layzer-Irvine: |Delta(K+U+W) + int H(2K+W+3(gamma-1)U+V_visc) dt| / |W| = {li['violation']:.3e} "
             f"(largest over the run {li['max_violation']:.3e}; without the viscous term "
             f"{li['violation_without_viscosity']:.3e}); K {li['K'][-1]:.4g}, U {li['U'][-1]:.4g}, "
             f"W {li['W'][-1]:.4g} at the end"]
    for z, c in result["clustering"].items():
        lines.append(f"z = {z}: DM density variance {c['dm_variance']:.4g}, gas {c['gas_variance']:.4g}, "
                     f"median T {c['median_temperature']:.4g} K, T-rho slope {c['temperature_density_slope']:.3f}")
    for kind in ("wall", "cpu"):
        lines.append(f"{kind} time per step (ms): "
                     + ", ".join(f"{k} {v:.1f}" for k, v in t[f"{kind}_per_step_ms"].items())
                     + "; per particle and step (us): "
                     + ", ".join(f"{k} {v:.2f}" for k, v in t[f"{kind}_per_particle_step_us"].items()))
    return "\n".join(lines)


def main(argv=None):
    """python -m sphdi lcdm: the gas + dark-matter box, its energy equation, timing and figures."""
    parser = argparse.ArgumentParser(prog="python -m sphdi lcdm",
                                     description="A flat Lambda-CDM box with gas and dark matter (2LPT ICs at "
                                                 "z = 49, DISPH or SSPH + PPPM gravity, fix disph/cosmo) to z = 0: "
                                                 "Layzer-Irvine energy equation, wall-time split, SWIFT snapshots")
    cosmo_scenes.add_box_arguments(parser, 32, "particles per dimension per species", None,
                                   f"comoving box edge in Mpc (default {DEFAULT_BOX_MPC_H:g} Mpc/h)",
                                   DEFAULT_Z_BEGIN, DEFAULT_OUTPUTS, "out/lcdm")
    parser.add_argument("--formulation", nargs="+", default=list(FORMULATIONS), choices=FORMULATIONS)
    parser.add_argument("--dlna", type=float, default=Options.dlna)
    parser.add_argument("--accel", type=float, default=Options.accel)
    parser.add_argument("--pair-extra", default="", help="more pair disph keywords, e.g. 'exponent auto 100'")
    parser.add_argument("--figures", help="directory of the figures (e.g. doc/figures/cosmology)")
    args = parser.parse_args(argv)
    options = Options(dlna=args.dlna, accel=args.accel, nprocs=args.np, pair_extra=args.pair_extra)
    results = {}
    for formulation in args.formulation:
        results[formulation] = run(os.path.join(args.out, f"{formulation}_n{args.n}"), n=args.n,
                                   formulation=formulation, box=args.box, z_begin=args.z_begin, outputs=args.z,
                                   seed=args.seed, options=options)
        print(summary(results[formulation]))
    if args.figures:
        from . import plots

        os.makedirs(args.figures, exist_ok=True)
        early = sorted(args.z)[1] if len(args.z) > 1 else args.z[0]
        for formulation, result in results.items():
            by_z = dict(zip(result["outputs"], result["snapshots"]))
            print(plots.temperature_density(
                {f"z = {z:g}": by_z[z] for z in (early, 0.0) if z in by_z},
                os.path.join(args.figures, f"lcdm_phase_{formulation}.png"), title=f"{formulation}, 2 x {args.n}^3"))
            if 0.0 in by_z:
                print(plots.projected_density(by_z[0.0], os.path.join(args.figures, f"lcdm_maps_{formulation}.png"),
                                              title=f"{formulation}, 2 x {args.n}^3, z = 0"))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
