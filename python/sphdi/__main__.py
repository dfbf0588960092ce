"""Command line of SPH-DI.

    python -m sphdi demo [--out DIR] [--n N] [--np N]
        The 3-D Sod shock tube with disph, ssph and sph/idealgas side by side
        (profile figure, table of L1 errors, contact blip, wall time, energy error).

    python -m sphdi validate [sod|kh|mcnally|square|all] [--n N ...] [--np N] [--out DIR]
        The three standard tests (and McNally's KH test), quantitative tables and
        figures written to DIR (default out/validation).  --n overrides the
        resolutions of every selected test; --publish DOC fills DOC's generated
        block with them (make validate: doc/validation.md).

    python -m sphdi extremes [--quick] [--only TEST ...] [--out DIR] [--doc PAGE]
        The stability envelope (strong shocks, contrasts, vacuum, resolution,
        long runs, time step, energy scale) written to doc/stability.md.

    python -m sphdi metrics {sod,kh,mcnally,square,...} --n N DUMP [DUMP ...] [--t T]
        The validation metrics of every snapshot in the dumps written by those
        scripts, in time order (the scene is rebuilt from its name and n): Sod L1
        errors and contact blip at the snapshot's time (ITEM: TIME, else T), KH
        mode amplitude, square metrics against the first snapshot.

    python -m sphdi run {SCENE --n N | INPUT_SCRIPT} [--scheme S] [--t T ...] [--out DIR] [--no-progress]
        Run a scene (one of the names of `scene`) with one scheme, or a LAMMPS
        input script in its directory, with a progress bar of the simulated time
        and each distinct LAMMPS warning printed once with its count.  A scene's
        run writes scene.data, in.run, log.lammps and its dumps into DIR.

    python -m sphdi gravity {evrard,plot} [...]
        Self-gravity: the Evrard collapse with DISPH and SSPH (sphdi.gravity;
        options: python -m sphdi gravity evrard --help).

    python -m sphdi starts [--n N ...] [--out DIR] [--publish DOC]
        The 3-D Sod tube from two perfect simple cubic lattices, the same jittered by
        5% of the spacing, and a glass, for disph and ssph: star-region density and
        contact blip (doc/validation.md, "Lattice, jittered lattice or glass").

    python -m sphdi glass --n N [--dimension D] [--box LX LY [LZ]] [--rho RHO] [--u U] -o FILE
        A periodic glass of N particles (sphdi.scenes.glass, cached) in a box of the
        given edges (default: mean spacing 1) as a LAMMPS data file (atom_style sph,
        type 1, density RHO, specific energy U); prints the number-density scatter.

    python -m sphdi cosmo-ics -o PREFIX --box L --n N --z Z [--omega-m ... --lpt 1|2 ...]
        Cosmological initial conditions (Zel'dovich / 2LPT, gas and dark matter)
        as PREFIX.data (LAMMPS), PREFIX.hdf5 (SWIFT layout) and PREFIX.gadget.hdf5
        (GADGET IC layout); see doc/snapshots.md.

    python -m sphdi linear-growth [--n 64] [--box L] [--z Z ...] [--sigma8 S] [--lattice] [--out DIR]
        A dark-matter-only box from 2LPT ICs (fix disph/cosmo + grav/long + PPPM):
        P(k, a) / (P(k, a_i) (D(a)/D(a_i))^2) per k bin and redshift, and with --lattice
        what linear theory gives on the particle lattice (doc/cosmology.md).

    python -m sphdi snapshot DUMP [DUMP ...] --ics PREFIX.hdf5 -o NAME
        LAMMPS dump frames of a cosmological run -> SWIFT-layout HDF5 snapshots.

    python -m sphdi pancake [--n 32 64 128] [--out DIR] [--figure PNG] [--formulation disph ssph ...]
                            [--dark-matter]
        The Zel'dovich pancake (Einstein-de Sitter, 64 Mpc/h, caustic at z = 1) through
        LAMMPS with self-gravity, gas only or (--dark-matter) gas and dark matter:
        errors against the Zel'dovich solution at z = 3 and 1.5, shock and central
        entropy at z = 0, SWIFT-layout snapshots pancake_*.hdf5; see doc/cosmology.md.

    python -m sphdi lcdm [--n 32] [--formulation disph ssph] [--out DIR] [--figures DIR]
        A flat Lambda-CDM box, 2 x n^3 gas + dark matter from z = 49 to 0 (DISPH or SSPH,
        PPPM gravity, fix disph/cosmo): the Layzer-Irvine energy equation, the wall-time
        split, SWIFT-layout snapshots lcdm_*.hdf5 and figures; see doc/cosmology.md.

    python -m sphdi ics-to-data FILE.hdf5 -o FILE.data [--length-unit kpc ...]
        SWIFT or GADGET HDF5 initial conditions -> LAMMPS data file.

    python -m sphdi scene {sod,kh,kh-slab,kh-cube,mcnally,square,uniform} --n N -o FILE [--scripts]
        Write the initial particles as a LAMMPS data file (atom_style sph) and,
        with --scripts, the input script of every applicable scheme beside it
        (in.<stem>.disph, in.<stem>.ssph, in.<stem>.idealgas), runnable with
        `lmp -in in.<stem>.disph`.
"""
import argparse
import dataclasses
import importlib
import os
import sys

SCENES = ("sod", "kh", "kh-slab", "kh-cube", "mcnally", "square", "square-3d", "uniform")


def _options(args):
    """The scheme-parameter overrides of the command line (a dict, None if none)."""
    kwargs = {}
    if getattr(args, "nngb", None):
        kwargs["nngb"] = args.nngb
    if getattr(args, "alpha", None) is not None:
        kwargs["viscosity"] = (args.alpha, 3.0)
    if getattr(args, "switch", None):
        kwargs["switch"] = args.switch
    if getattr(args, "kernel", None):
        kwargs["kernel"] = args.kernel
    if getattr(args, "cfl", None):
        kwargs["cfl"] = args.cfl
    return kwargs or None


def build_scene(name, n, dimension=None, lattice_kind="glass"):
    """The scene of the command line's scene names, with the default output
    times of its input scripts."""
    from . import scenes

    if name == "sod":
        scene = scenes.sod(n_left=n, dimension=dimension or 3, lattice_kind=lattice_kind)
        return scene, [0.1, 0.2]
    if name in ("kh", "kh-slab", "kh-cube"):
        if name == "kh":
            scene = scenes.kelvin_helmholtz("seed", n=n, dimension=dimension or 2, lattice_kind=lattice_kind)
        else:
            scene = scenes.kelvin_helmholtz("seed", n=n, dimension=3, lattice_kind=lattice_kind,
                                            slab_thickness=scenes.KH_SLAB_THICKNESS if name == "kh-slab" else None)
        tau = scene.meta["tau_kh"]
        return scene, [0.5 * tau * k for k in range(1, 7)]
    if name == "mcnally":
        scene = scenes.kelvin_helmholtz("mcnally", n=n,
                                        lattice_kind="cubic" if lattice_kind == "glass" else lattice_kind)
        return scene, [0.5, 1.0, 1.5]
    if name in ("square", "square-3d"):
        dim = 3 if name == "square-3d" else (dimension or 2)
        return scenes.square(n=n, dimension=dim, lattice_kind=lattice_kind), [1.0, 2.0, 4.0]
    if name == "uniform":
        return scenes.uniform(n=n, dimension=dimension or 3, lattice_kind=lattice_kind), [0.5]
    raise ValueError(f"unknown scene {name!r}; expected one of {SCENES}")


def write_scene(name, n, output, dimension=None, lattice_kind="glass", scripts=False, options=None):
    """Write the data file (and the input scripts); returns the paths written."""
    from . import lammps_data, run
    from .validate import default_options

    scene, times = build_scene(name, n, dimension, lattice_kind)
    if not isinstance(options, run.Options):
        test = {"kh-slab": "kh", "kh-cube": "kh", "square-3d": "square"}.get(name, name)
        options = dataclasses.replace(default_options(test, scene.dimension), **(options or {}))
    directory = os.path.dirname(os.path.abspath(output))
    os.makedirs(directory, exist_ok=True)
    lammps_data.write_data(output, scene, title=f"SPH-DI scene {name}, n = {n}, {scene.n} particles "
                                                f"({scene.meta.get('lattice_kind')}; python -m sphdi scene)")
    written = [output]
    if scripts:
        stem = os.path.splitext(os.path.basename(output))[0]
        for scheme in run.SCHEMES:
            if scheme == "sph/idealgas" and abs(scene.gamma - 1.4) > 1e-12:
                continue  # hard-wired gamma = 1.4: not applicable
            text = run.input_script(scene, scheme, times, os.path.basename(output), options)
            text = (f"# generated by: python -m sphdi scene {name} --n {n} -o {os.path.basename(output)} --scripts\n"
                    f"# run with:     lmp -in in.{stem}.{scheme.split('/')[-1]}\n") + text
            path = os.path.join(directory, f"in.{stem}.{scheme.split('/')[-1]}")
            with open(path, "w") as fh:
                fh.write(text)
            written.append(path)
    return written


def write_glass(n, dimension, output, box=None, rho=1.0, u=1.0, seed=0):
    """Write a periodic glass of ``n`` particles (:func:`sphdi.scenes.glass`) in
    the box [0, box) as a data file; returns (path, number-density scatter)."""
    import numpy as np

    from . import lammps_data, scenes

    edges = np.full(dimension, n ** (1.0 / dimension)) if not box else np.asarray(box, dtype=float)
    if len(edges) != dimension:
        raise ValueError(f"--box needs {dimension} edge lengths for a {dimension}-d glass, got {len(edges)}")
    frac = scenes.glass(n, dimension, shape=edges, seed=seed)
    scatter = scenes.glass_relaxation(n, dimension, shape=edges, seed=seed)["scatter"]
    x = np.zeros((n, 3))
    x[:, :dimension] = frac * edges
    volume = float(np.prod(edges))
    spacing = (volume / n) ** (1.0 / dimension)
    bounds = [(0.0, float(a)) for a in edges] + ([(-0.5 * spacing, 0.5 * spacing)] if dimension == 2 else [])
    scene = scenes.Scene(x, np.zeros_like(x), np.full(n, rho * volume / n), np.full(n, float(u)),
                         np.full(n, float(rho)), np.ones(n, dtype=int), tuple(bounds), dimension,
                         (True, True, True), 5.0 / 3.0, dict(name="glass"))
    lammps_data.write_data(output, scene, title=f"SPH-DI glass, {n} particles (python -m sphdi glass)")
    return output, scatter


def print_metrics(name, n, dumps, t=None, dimension=None, lattice_kind="glass"):
    """Print the validation metrics of the snapshots in dump files of the scene
    ``name``, in time order (each snapshot's ITEM: TIME, else ``t`` or the scene's
    last output time)."""
    from . import analysis, lammps_data

    scene, times = build_scene(name, n, dimension, lattice_kind)
    snaps = [dict(s, file=d) for d in dumps for s in lammps_data.read_dump(d)]
    for s in snaps:
        if s["time"] is None:
            s["time"] = times[-1] if t is None else t
    snaps.sort(key=lambda s: s["time"])
    labels = [f"{s['file']} (t={s['time']:g})" for s in snaps]
    if name == "sod":
        for label, s in zip(labels, snaps):
            m = analysis.sod_metrics(scene, s, s["time"])
            print(f"{label}: L1(rho)={m['l1_rho']:.4f} L1(P)={m['l1_p']:.4f} L1(vx)={m['l1_vx']:.4f} "
                  f"blip={m['blip']:.3f} P_plateau={m['rarefaction_plateau']:.3f} (exact {m['p_star']:.3f})")
    elif name in ("kh", "kh-slab", "kh-cube", "mcnally"):
        for label, M in zip(labels, analysis.kh_amplitudes(scene, snaps)):
            print(f"{label}: M={M:.5f}")
    elif name in ("square", "square-3d"):
        for label, s in zip(labels[1:], snaps[1:]):
            m = analysis.square_metrics_nd(scene, snaps[0], s)
            print(f"{label}: " + " ".join(f"{k}={v:.4g}" for k, v in m.items()))
    else:
        raise ValueError(f"no metrics for scene {name!r}")


def run_target(target, n=None, scheme="disph", times=None, out=None, nprocs=1, dimension=None,
               lattice_kind="glass", options=None, progress=None, t_end=None):
    """``python -m sphdi run``: run the scene named ``target`` (run.run, its
    outputs in ``out``) or, when ``target`` is a file, that LAMMPS input script
    in its own directory (the progress bar's end is ``t_end``).  Returns the
    run.Result of a scene, the wall time of a script."""
    from . import run

    if os.path.isfile(target):
        directory = os.path.dirname(os.path.abspath(target))
        wall = run.execute(os.path.basename(target), directory, nprocs, progress=progress, t_end=t_end,
                           label=os.path.basename(target))
        print(f"{target}: {wall:.1f} s, log in {os.path.join(directory, 'log.lammps')}")
        return wall
    if target not in SCENES:
        raise SystemExit(f"python -m sphdi run: {target!r} is neither an input script nor a scene "
                         f"({', '.join(SCENES)})")
    if n is None:
        raise SystemExit("python -m sphdi run: a scene needs --n (particles per unit length)")
    from .validate import default_options

    scene, default_times = build_scene(target, n, dimension, lattice_kind)
    test = {"kh-slab": "kh", "kh-cube": "kh", "square-3d": "square"}.get(target, target)
    opts = dataclasses.replace(default_options(test, scene.dimension), **(options or {}), progress=progress)
    out = out or os.path.join("out", "run", f"{target}_n{n}_{scheme.replace('/', '_')}")
    res = run.run(scene, scheme, sorted(times or default_times), out, nprocs, opts)
    e = res.thermo["etotal"]
    print(f"{target} {scheme}: {scene.n} particles, {res.steps} steps to t = {res.thermo['time'][-1]:g}, "
          f"{res.wall:.1f} s, energy change {(e[-1] - e[0]) / abs(e[0]):.2e}, "
          f"{sum(res.warnings.values())} warnings; outputs in {out}")
    return res


# subcommands whose options their own module parses: name -> module of sphdi
DELEGATED = {"extremes": "extremes", "gravity": "gravity", "cosmo-ics": "cosmo_scenes",
             "linear-growth": "linear_growth", "pancake": "pancake", "lcdm": "lcdm"}


def build_parser():
    """The argument parser of ``python -m sphdi`` (extremes and gravity pass their
    arguments to their own parsers)."""
    parser = argparse.ArgumentParser(prog="python -m sphdi", description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    # python -m sphdi extremes|gravity ...: the command lines of sphdi.extremes and
    # sphdi.gravity passed on as they are
    sub.add_parser("extremes", add_help=False,
                   help="the stability envelope of doc/stability.md (options: python -m sphdi extremes --help)")
    sub.add_parser("gravity", add_help=False,
                   help="self-gravity: the Evrard collapse (options: python -m sphdi gravity --help)")
    # cosmological I/O: the command lines of sphdi.cosmo_scenes and sphdi.snapshots
    sub.add_parser("cosmo-ics", add_help=False, help="cosmological ICs (options: python -m sphdi cosmo-ics --help)")
    sub.add_parser("linear-growth", add_help=False,
                   help="linear growth of a dark-matter box (options: python -m sphdi linear-growth --help)")
    sub.add_parser("snapshot", add_help=False, help="LAMMPS dumps -> SWIFT-layout HDF5 snapshots")
    sub.add_parser("ics-to-data", add_help=False, help="SWIFT/GADGET HDF5 ICs -> LAMMPS data file")
    sub.add_parser("pancake", add_help=False,
                   help="the Zel'dovich pancake (options: python -m sphdi pancake --help)")
    sub.add_parser("lcdm", add_help=False,
                   help="a Lambda-CDM box with gas and dark matter (options: python -m sphdi lcdm --help)")

    def lattice_option(p):
        p.add_argument("--lattice", default="glass", choices=("glass", "cubic", "hex", "hcp"),
                       help="initial particle arrangement (default glass)")

    def pair_options(p, where=""):
        p.add_argument("--alpha", type=float, help=f"viscosity alpha of pair disph{where} (default 1)")
        p.add_argument("--switch", choices=("none", "balsara", "mm97", "cd10"),
                       help=f"viscosity switch of pair disph{where}")
        p.add_argument("--nngb", type=float, help=f"neighbor number{where} (default 50 in 3-D, 20 in 2-D)")
        p.add_argument("--kernel", choices=("cubic", "wendland2", "wendland4"), help=f"kernel of pair disph{where}")

    def scheme_options(p):
        p.add_argument("--np", type=int, default=1, help="MPI ranks per run (default 1)")
        lattice_option(p)
        pair_options(p)

    p = sub.add_parser("validate", help="run the validation tests")
    p.add_argument("test", nargs="?", default="all", choices=("sod", "kh", "mcnally", "square", "all"),
                   help="the test to run (default all)")
    p.add_argument("--n", type=int, nargs="+", help="resolutions (override the defaults of every selected test)")
    p.add_argument("--out", default="out/validation", help="directory of runs, tables and figures")
    p.add_argument("--reuse", action="store_true",
                   help="reuse finished runs in OUT/runs whose input script and data file match (not after a "
                        "plugin rebuild)")
    p.add_argument("--publish", metavar="DOC",
                   help="also fill DOC's generated block with the tables and copy the figures beside it "
                        "(make validate: doc/validation.md)")
    scheme_options(p)

    p = sub.add_parser("demo", help="3-D Sod tube with disph, ssph and sph/idealgas side by side")
    p.add_argument("--out", default="out/demo", help="directory of the runs, figure and table")
    p.add_argument("--n", type=int, default=None, help="n_left of the Sod tube")
    scheme_options(p)

    p = sub.add_parser("run", help="run a scene or an input script with a progress bar; warnings counted")
    p.add_argument("target", help=f"a scene ({', '.join(SCENES)}) or the path of a LAMMPS input script")
    p.add_argument("--n", type=int, help="resolution of a scene (particles per unit length)")
    p.add_argument("--scheme", default="disph", choices=("disph", "ssph", "sph/idealgas"),
                   help="scheme of a scene's run (default disph)")
    p.add_argument("--t", type=float, nargs="+", help="output times of a scene's run (default: the scene's); "
                                                      "the run ends at the last")
    p.add_argument("--out", help="run directory of a scene (default out/run/<scene>_n<N>_<scheme>)")
    p.add_argument("--dimension", type=int, choices=(2, 3), help="dimension of the scene (default: the scene's)")
    p.add_argument("--cfl", type=float, help="Courant factor of fix disph/dt (default 0.3)")
    p.add_argument("--t-end", type=float, help="end time of an input script's run, for the progress bar")
    p.add_argument("--no-progress", action="store_true", help="no progress bar (there is none when stderr "
                                                              "is not a terminal)")
    scheme_options(p)

    p = sub.add_parser("scene", help="write a scene's data file (and input scripts)")
    p.add_argument("name", choices=SCENES, help="the scene")
    p.add_argument("--n", type=int, required=True, help="resolution (particles per unit length)")
    p.add_argument("-o", "--output", required=True, help="data file to write")
    p.add_argument("--dimension", type=int, choices=(2, 3), help="dimension of the scene (default: the scene's)")
    lattice_option(p)
    p.add_argument("--scripts", action="store_true", help="also write in.<stem>.<scheme> beside the data file")
    pair_options(p, " in the scripts")

    p = sub.add_parser("starts", help="3-D Sod tube from a lattice, a jittered lattice and a glass")
    p.add_argument("--n", type=int, nargs="+", help="n_left of the Sod tube (default 32 64)")
    p.add_argument("--out", default="out/starts", help="directory of the runs (default out/starts)")
    p.add_argument("--publish", metavar="DOC", help="fill DOC's generated block with the table (doc/validation.md)")

    p = sub.add_parser("glass", help="write a periodic glass as a LAMMPS data file")
    p.add_argument("--n", type=int, required=True, help="number of particles")
    p.add_argument("--dimension", type=int, choices=(2, 3), default=3, help="2 or 3 (default 3)")
    p.add_argument("--box", type=float, nargs="+", metavar="L",
                   help="box edge lengths, one per dimension (default: mean spacing 1)")
    p.add_argument("--rho", type=float, default=1.0, help="mass density (sets the mass; default 1)")
    p.add_argument("--u", type=float, default=1.0, help="specific internal energy (default 1)")
    p.add_argument("--seed", type=int, default=0, help="random start (default 0)")
    p.add_argument("-o", "--output", required=True, help="data file to write")

    p = sub.add_parser("metrics", help="validation metrics of dumps of a scene's run")
    p.add_argument("name", choices=SCENES, help="the scene the dumps come from")
    p.add_argument("--n", type=int, required=True, help="resolution of the scene (particles per unit length)")
    p.add_argument("dumps", nargs="+", help="dump files (dump custom with id type x y z vx vy vz c_rho c_e)")
    p.add_argument("--t", type=float, help="time of the dump (Sod; default the last output time)")
    p.add_argument("--dimension", type=int, choices=(2, 3), help="dimension of the scene (default: the scene's)")
    lattice_option(p)
    return parser


def main(argv=None):
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv[:1] and argv[0] in DELEGATED:
        # a subcommand with a parser of its own, in the module that does the work
        return importlib.import_module(f".{DELEGATED[argv[0]]}", __package__).main(argv[1:])
    if argv[:1] in (["snapshot"], ["ics-to-data"]):
        from . import snapshots

        return snapshots.main(argv)
    args = build_parser().parse_args(argv)
    from . import validate

    if args.command == "validate":
        from .run import RunCache

        validate.run_validation(args.test, ns=args.n, out=args.out, nprocs=args.np, lattice_kind=args.lattice,
                                options=_options(args), publish_to=args.publish,
                                cache=RunCache() if args.reuse else None)
    elif args.command == "demo":
        validate.demo(out=args.out, n=args.n or validate.DEMO_SOD_N, nprocs=args.np, lattice_kind=args.lattice,
                      options=_options(args))
    elif args.command == "run":
        run_target(args.target, args.n, args.scheme, args.t, args.out, args.np, args.dimension, args.lattice,
                   _options(args), progress=False if args.no_progress else None, t_end=args.t_end)
    elif args.command == "scene":
        for path in write_scene(args.name, args.n, args.output, args.dimension, args.lattice, args.scripts,
                                _options(args)):
            print(path)
    elif args.command == "starts":
        from . import docs, tables

        table = tables.sod_starts_table(validate.sod_starts(args.n or validate.SOD_STARTS_N, out=args.out))
        print(table)
        if args.publish:
            docs.fill_block(args.publish, validate.STARTS_BEGIN, validate.STARTS_END, table)
    elif args.command == "glass":
        path, scatter = write_glass(args.n, args.dimension, args.output, args.box, args.rho, args.u, args.seed)
        print(f"{path}: {args.n} particles, number-density scatter {scatter:.4f}")
    elif args.command == "metrics":
        print_metrics(args.name, args.n, args.dumps, args.t, args.dimension, args.lattice)
    return 0


if __name__ == "__main__":
    sys.exit(main())
