"""SPH-DI benchmarks (make bench): cost per particle-step of pair disph (disph and
ssph) against LAMMPS' sph/idealgas + sph/rhosum on the same particles, its split, the
scaling with N and with MPI ranks, the neighbor-list efficiency at a 100:1 density
contrast, and the accuracy/cost trade (Pareto plot) on the Sod tube. Every timed run
is the run a user makes (the input of sphdi.run, with fix disph/dt and snapshots) on
the glass the package starts from, cut to a fixed number of steps.

The machine is shared and noisy: schemes are interleaved within each repeat and the
tables report medians and ratios to sph/idealgas measured in the same repeat.
Writes out/bench/results.json, out/bench/results.md and PNG plots.

--compare REV_A REV_B times the cost rows of pair disph with two builds of SPH-DI
(each commit's plugin built in its own directory, its input written by its own
sphdi.run; "." is this tree), the two interleaved within each repeat, so that a
speed-up is a measured ratio.

--threads times pair disph on 1 rank with 1 and 2 OpenMP threads (OMP_NUM_THREADS,
LAMMPS' thread count), interleaved, on the glass tubes of --sizes.

--timebins times fix disph/kdk with time bins (bins 8, limiter 2 and 1, forces
active) against one step for all (bins 0), interleaved, on the 3-D Sedov blast of
sphdi.timebins_study (n = --timebins-n, 24 with --quick, else 40) on 1 and 2
ranks, and on the Evrard collapse of sphdi.gravity (about 2000 particles, 1 rank):
particle-updates, sub-steps, CPU and wall time, the cost of a particle-update
against that of a particle-step of one step for all, the shock radius and the
energy error of each (make bench adds these rows, 2 repeats).

--footprint [REV ...] measures the memory and the set-up time of the user's run on
1 rank at the sizes of --sizes with each build (default: this tree) and each
scheme of --footprint-schemes (default disph; sph/idealgas and read_data, the
atoms read and given pair disph's ghost atoms with no pair style, give the
floor LAMMPS sets), interleaved:
the peak resident set of the process (its slope over N is the memory per
particle) and the wall time outside LAMMPS' run loops (per 100k particles, also
as a slope), with fix disph/h's part of the set-up (the first list build and h
solve).
"""
import argparse
import dataclasses
import json
import os
import re
import statistics
import subprocess
import sys

import numpy as np

import sphdi
from sphdi import analysis, gravity, lammps_data, run, scenes, sph, timebins_study

SCHEMES = ("disph", "ssph", "sph/idealgas")
# the accuracy options of pair disph in the Pareto data (scheme, keywords): the
# viscosity switches, artificial conduction and the energy exponent of DISPH, and
# SSPH with the switch and conduction
OPTIONS = (("disph", "switch balsara"), ("disph", "switch mm97"), ("disph", "switch cd10"),
           ("disph", "conduction 1 price"), ("disph", "conduction 1 velocity"),
           ("disph", "switch cd10 conduction 1 price"), ("disph", "exponent auto 100"),
           ("ssph", "switch cd10 conduction 1 price"))
SECTIONS = ("Pair", "Neigh", "Comm", "Modify", "Output")
SPLIT = SECTIONS + ("list build", "h solve + sums")
# fix disph/h's timers of the list build and of the h solve + sums (vector 8, 9)
TIMERS = "f_h[8] f_h[9]"
DUMP_EVERY_STEPS = 10    # a snapshot about every 10 steps, as a user's run writes them


@dataclasses.dataclass
class Variant:
    """One build of SPH-DI to time: the LAMMPS executable and the environment
    that has it load that build's plugin."""
    name: str
    executable: str = None      # None: this environment's lmp (with this tree's plugin)
    env: dict = None
    python: str = None          # its python/ directory (None: this tree's sphdi)

    def input_script(self, scene, scheme, times, options):
        """The input of the user's run of ``scene`` by this build's own
        :func:`sphdi.run.input_script` (the run layer is part of the build)."""
        if self.python is None:
            return run.input_script(scene, scheme, times, "scene.data", options)
        import pickle
        import site

        # python -S: without the site hooks, which would import this tree's
        # editable sphdi; the build's sphdi first, then the packages of this venv
        path = [self.python] + site.getsitepackages()
        code = (f"import pickle, sys\nsys.path[:0] = {path!r}\nfrom sphdi import run\n"
                "scene, scheme, times, options = pickle.load(sys.stdin.buffer)\n"
                "assert run.__file__.startswith(sys.path[0])\n"
                "sys.stdout.write(run.input_script(scene, scheme, times, 'scene.data', options))\n")
        return subprocess.run([sys.executable, "-S", "-c", code], input=pickle.dumps((scene, scheme, times, options)),
                              capture_output=True, check=True).stdout.decode()


def this_tree():
    """This tree's build: its plugin on LAMMPS_PLUGIN_PATH (for the wheel's lmp
    binary; this environment's launcher finds it by itself)."""
    return Variant("this tree", env=dict(os.environ, LAMMPS_PLUGIN_PATH=sphdi.plugin_dir()))


def build_commit(rev, out):
    """The sources of commit ``rev`` (git archive, so the repository's worktrees
    are left alone) under ``out``/compare with their own CMake build of the
    plugin (against this environment's LAMMPS wheel); the
    Variant that runs it: the wheel's lmp binary with LAMMPS_PLUGIN_PATH set to
    that build (so the plugin of this tree is not loaded)."""

    from sphdi import _plugin

    repo = subprocess.run(["git", "rev-parse", "--show-toplevel"], capture_output=True, text=True,
                          check=True, cwd=os.path.dirname(os.path.abspath(__file__))).stdout.strip()
    sha = subprocess.run(["git", "rev-parse", "--short", rev], capture_output=True, text=True,
                         check=True, cwd=repo).stdout.strip()
    tree = os.path.abspath(os.path.join(out, "compare", sha))
    if not os.path.isdir(tree):
        os.makedirs(tree)
        archive = subprocess.run(["git", "archive", sha], capture_output=True, check=True, cwd=repo).stdout
        subprocess.run(["tar", "-x", "-C", tree], input=archive, check=True)
    build = os.path.join(tree, "build", "bench")
    subprocess.run(["cmake", "-S", tree, "-B", build, f"-DPython3_EXECUTABLE={sys.executable}",
                    "-DSPHDI_ENABLE_TESTING=OFF", "-DCMAKE_BUILD_TYPE=Release"], check=True,
                   stdout=subprocess.DEVNULL)
    subprocess.run(["cmake", "--build", build, "-j", os.environ.get("JOBS", "1")], check=True,
                   stdout=subprocess.DEVNULL)
    _plugin.preload_mpi()    # the wheel's lmp needs the MPI library on LD_LIBRARY_PATH
    env = dict(os.environ, LAMMPS_PLUGIN_PATH=build,
               LAMMPS_POTENTIALS=os.path.join(tree, "potentials"))
    return Variant(f"{rev} ({sha})", wheel_lmp(), env, os.path.join(tree, "python"))


def wheel_lmp():
    """The LAMMPS wheel's lmp binary (the environment of this process, importing
    sphdi, has it find the MPI library and this tree's plugin)."""
    import lammps

    return os.path.join(os.path.dirname(lammps.__file__), "lmp")


def bench_options(scene, scheme, nngb, steps):
    """The run a user makes (fix disph/dt, a snapshot about every DUMP_EVERY_STEPS
    steps), cut to ``steps`` steps, with fix disph/h's timers in the thermo row.
    Returns the output times and the Options."""
    h_dense = sph.smoothing_length(np.max(scene.rho / scene.mass), scene.dimension, nngb)
    c = np.sqrt(scene.gamma * (scene.gamma - 1) * scene.u).max()
    dt = 0.3 * 2 * h_dense / (2 * c)     # fix disph/dt's first step at rest
    interval = float(f"{DUMP_EVERY_STEPS * dt:.2g}")
    # output times far beyond the steps run: the step count ends the run
    times = [interval * k for k in range(1, 4 * steps // DUMP_EVERY_STEPS + 10)]
    extra = TIMERS if scheme in ("disph", "ssph") else ""
    return times, run.Options(nngb=nngb, steps=steps, extra_thermo=extra, thermo_every=steps,
                              progress=False)


def parse_timing(log, steps):
    """Of the run of ``steps`` steps in a LAMMPS log: loop time, CPU time, the
    per-section seconds (for pair disph the Modify section split further into
    fix disph/h's list build and h solve + sums, its timers in the thermo row),
    the builds of fix disph/h's list (LAMMPS' reneighborings for sph/idealgas)
    and the mean h evaluations per particle and solve."""
    loops = list(re.finditer(r"Loop time of ([0-9.eE+-]+) on \d+ procs for (\d+) steps", log))
    k = [int(m.group(2)) for m in loops].index(steps)
    loop = float(loops[k].group(1))
    # the run's own text: its thermo rows and fix messages before its "Loop time"
    # line, its timer breakdown after it
    before = log[loops[k - 1].end() if k > 0 else 0:loops[k].start()]
    after = log[loops[k].end():loops[k + 1].start() if k + 1 < len(loops) else len(log)]
    cpu_use = float(re.search(r"([0-9.]+)% CPU use", after).group(1))
    split = {}
    for name in SECTIONS:
        hit = re.search(rf"^{name}\s*\|\s*([0-9.eE+-]+)\s*\|\s*([0-9.eE+-]+)", after, re.M)
        split[name] = float(hit.group(2)) if hit else 0.0
    split["list build"] = split["h solve + sums"] = 0.0
    iterations = None
    stats = re.search(r"(\d+) list builds, ([0-9.eE+-]+) h iterations per particle", before)
    if stats:
        builds, iterations = int(stats.group(1)), float(stats.group(2))
        # the timers count from the run's setup: the rows of its first and last step
        rows = [line.split() for line in before.splitlines() if line.split()[:1] in (["0"], [str(steps)])]
        first, last = rows[-2], rows[-1]
        split["list build"] = float(last[-2]) - float(first[-2])
        split["h solve + sums"] = float(last[-1]) - float(first[-1])
    else:
        builds = int(re.search(r"Neighbor list builds = (\d+)", after).group(1))
    return loop, loop * cpu_use / 100.0, split, builds, iterations


def time_run(scene, scheme, workdir, nngb, steps, nprocs=1, variant=None, threads=None):
    """Run ``steps`` steps of the user's run of ``scene`` with ``scheme`` (its input
    script by :func:`sphdi.run.input_script`) with ``variant``'s SPH-DI, on
    ``threads`` OpenMP threads per rank (None: as the environment says); returns
    the wall loop time, CPU time (1 rank), the split, the list builds and the mean
    h evaluations per particle and solve."""
    variant = variant or this_tree()
    if threads is not None:
        variant = dataclasses.replace(variant, env=dict(variant.env or os.environ,
                                                        OMP_NUM_THREADS=str(threads)))
    os.makedirs(workdir, exist_ok=True)
    data = os.path.join(workdir, "scene.data")
    if not os.path.exists(data):
        lammps_data.write_data(data, scene)
    times, options = bench_options(scene, scheme, nngb, steps)
    # every run in a fresh process: no state carried between instances
    run.run_script(variant.input_script(scene, scheme, times, options), workdir, "in.bench",
                   nprocs=nprocs, executable=variant.executable, env=variant.env).check(workdir)
    with open(os.path.join(workdir, "log.lammps")) as fh:
        loop, cpu, split, builds, iterations = parse_timing(fh.read(), steps)
    return dict(loop=loop, cpu=cpu, split=split, builds=builds, iterations=iterations)


def per_particle_step(t, n, steps):
    return 1e6 * t / (n * steps)


def tube(n_left, lattice_kind="glass"):
    """The 3-D Sod tube a user starts from (scenes.sod's defaults: a glass, its
    cross-section); ``lattice_kind`` "hcp" for the lattice row."""
    return scenes.sod(n_left=n_left, dimension=3, lattice_kind=lattice_kind)


def summary(samples, reference, n, steps):
    """The medians of one scheme's repeats; ``reference``: the repeats the ratio
    is taken against (the same repeat's run)."""
    return dict(
        wall_us=per_particle_step(statistics.median(x["loop"] for x in samples), n, steps),
        cpu_us=per_particle_step(statistics.median(x["cpu"] for x in samples), n, steps),
        ratio=statistics.median(a["loop"] / b["loop"] for a, b in zip(samples, reference)),
        cpu_ratio=statistics.median(a["cpu"] / b["cpu"] for a, b in zip(samples, reference)),
        builds_per_step=statistics.median(x["builds"] for x in samples) / steps,
        iterations=(statistics.median(x["iterations"] for x in samples)
                    if samples[0]["iterations"] is not None else None),
        split_us={k: per_particle_step(statistics.median(x["split"][k] for x in samples), n, steps)
                  for k in SPLIT})


def cost_table(out, sizes, repeats, steps, nngb, hcp_size):
    """Cost per particle-step of the three schemes on the glass tube at several N
    (and on the hcp lattice at ``hcp_size``), interleaved within each repeat."""
    rows = []
    cases = [(n_left, "glass") for n_left in sizes] + [(hcp_size, "hcp")]
    for n_left, kind in cases:
        scene = tube(n_left, kind)
        samples = {s: [] for s in SCHEMES}
        for _ in range(repeats):
            for scheme in SCHEMES:
                samples[scheme].append(time_run(
                    scene, scheme, f"{out}/cost/{kind}{n_left}/{scheme.replace('/', '_')}", nngb, steps))
        for scheme in SCHEMES:
            rows.append(dict(n=scene.n, n_left=n_left, lattice=kind, scheme=scheme,
                             **summary(samples[scheme], samples["sph/idealgas"], scene.n, steps)))
    return rows


def mpi_table(out, n_left, repeats, steps, nngb):
    scene = tube(n_left)
    rows = []
    for scheme in ("disph",):
        loops = {1: [], 2: []}
        for _ in range(repeats):
            for nprocs in (1, 2):
                r = time_run(scene, scheme, f"{out}/mpi/np{nprocs}", nngb, steps, nprocs=nprocs)
                loops[nprocs].append(r["loop"])
        t1, t2 = statistics.median(loops[1]), statistics.median(loops[2])
        rows.append(dict(scheme=scheme, n=scene.n, wall_np1=t1, wall_np2=t2, speedup=t1 / t2))
    return rows


THREADS = (1, 2)


def thread_table(out, sizes, repeats, steps, nngb):
    """pair disph (disph, ssph) on 1 rank with 1 and 2 OpenMP threads on the glass
    tubes, the two interleaved within each repeat: the speed-up is the median of
    the per-repeat ratios of the loop times, with the split of each."""
    rows = []
    for n_left in sizes:
        scene = tube(n_left)
        for scheme in ("disph", "ssph"):
            samples = {t: [] for t in THREADS}
            for _ in range(repeats):
                for t in THREADS:
                    samples[t].append(time_run(scene, scheme, f"{out}/threads/{n_left}/{scheme}/{t}",
                                               nngb, steps, threads=t))
            one, two = (summary(samples[t], samples[1], scene.n, steps) for t in THREADS)
            speedup = statistics.median(a["loop"] / b["loop"] for a, b in zip(samples[1], samples[2]))
            # the CPU time of all threads: the work threading adds (with threads that
            # sleep while they wait, OMP_WAIT_POLICY=passive, it does not depend on
            # the load of the machine as the wall time does)
            cpu_ratio = statistics.median(b["cpu"] / a["cpu"] for a, b in zip(samples[1], samples[2]))
            rows.append(dict(n=scene.n, scheme=scheme, one=one, two=two, speedup=speedup,
                             cpu_ratio=cpu_ratio))
    return rows


def thread_markdown(rows, load):
    lines = ["## OpenMP threads (1 rank)", "",
             f"Microseconds per particle-step of the run loop (wall, medians of the repeats, 1 and "
             f"2 threads interleaved), the speed-up (median of the per-repeat ratios 1 thread / 2 "
             f"threads of the loop time), the ratio 2 threads / 1 thread of the CPU time of all "
             f"threads (the work threading adds), and the split of each (Pair; fix disph/h's h "
             f"solve + sums and list build); OMP_WAIT_POLICY "
             f"{os.environ.get('OMP_WAIT_POLICY', 'unset')}, load average at the end {load}.", "",
             "| N | scheme | 1 thread us | 2 threads us | speed-up | CPU 2 / 1 | 1: Pair, solve, list | "
             "2: Pair, solve, list |", "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        split = [", ".join(f"{r[k]['split_us'][s]:.2f}" for s in ("Pair", "h solve + sums", "list build"))
                 for k in ("one", "two")]
        lines.append(f"| {r['n']} | {r['scheme']} | {r['one']['wall_us']:.2f} | {r['two']['wall_us']:.2f} | "
                     f"{r['speedup']:.2f} | {r['cpu_ratio']:.2f} | {split[0]} | {split[1]} |")
    return "\n".join(lines) + "\n"


# the time-bin rows: one step for all (the reference) and the time bins with the
# limiter, forces for the active particles only, on the 3-D Sedov blast of
# sphdi.timebins_study (SSPH, cfl 0.3, to a shock radius of 0.3)
BINS = 8
TIMEBINS = (("disph/kdk bins 0", ""),
            ("disph/kdk bins {bins} limiter 2 forces active", "bins {bins} limiter 2 forces active"),
            ("disph/kdk bins {bins} limiter 1 forces active", "bins {bins} limiter 1 forces active"))
RANKS = (1, 2)
# the Evrard collapse of sphdi.gravity (direct gravity, SSPH, to t = 0.8, the
# infall at about 0.8 of the free-fall speed): one step for all, bins
EVRARD = dict(n=2000, scheme="ssph", gravity="direct", t_end=0.8)
EVRARD_INTEGRATORS = (("disph/kdk bins 0", ""), (f"disph/kdk bins {BINS} limiter 2 forces active",
                                                 f"bins {BINS} limiter 2 forces active"))


def timebins_rows(samples, labels, key_cpu="cpu", key_wall="loop"):
    """The rows of runs {label: [the repeats' numbers]}, each against the first
    label's (one step for all) of the same repeat: medians of the repeats and of
    the per-repeat ratios of the CPU and wall times; the cost of a particle-update
    against that of a particle-step of one step for all."""
    base = samples[labels[0]]
    rows = []
    for label in labels:
        runs = samples[label]
        cpu = [r[key_cpu] for r in runs]
        rows.append(dict(
            integrator=label, n=runs[0]["N"], substeps=runs[0]["steps"], updates=runs[0]["updates"],
            updates_ratio=runs[0]["updates"] / base[0]["updates"],
            cpu=statistics.median(cpu), wall=statistics.median(r[key_wall] for r in runs),
            cpu_us_per_update=1e6 * statistics.median(cpu) / runs[0]["updates"],
            cost_ratio=statistics.median(a[key_cpu] / a["updates"] / (b[key_cpu] / b["updates"])
                                         for a, b in zip(runs, base)),
            cpu_ratio=statistics.median(a[key_cpu] / b[key_cpu] for a, b in zip(runs, base)),
            wall_ratio=statistics.median(a[key_wall] / b[key_wall] for a, b in zip(runs, base)),
            energy_error=runs[0].get("dE/E", float("nan")),
            radius_error=runs[0].get("R_sim/R_smooth-1", float("nan")),
            outcome=runs[0].get("outcome", "")))
    return rows


def child_cpu():
    """CPU seconds of the finished child processes of this one (the lmp runs)."""
    import resource

    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def timebins_table(out, n, repeats):
    """The time-bin rows: the Sedov blast at ``n`` particles per unit length on 1
    and 2 ranks (:func:`sphdi.timebins_study.study`, the integrators of TIMEBINS
    in turn, each repeat on 1 then 2 ranks), and the Evrard collapse of EVRARD
    on 1 rank (one step for all, then the bins, in each repeat; its CPU is that
    of the lmp process, set-up included: its input runs without LAMMPS' summary)."""
    labels = [label.format(bins=BINS) for label, _ in TIMEBINS]
    samples = {(nprocs, label): [] for nprocs in RANKS for label in labels}
    evrard = {label: [] for label, _ in EVRARD_INTEGRATORS}
    for _ in range(repeats):
        for nprocs in RANKS:
            for row in timebins_study.study(n, BINS, f"{out}/timebins/np{nprocs}", integrators=TIMEBINS,
                                            nprocs=nprocs):
                samples[nprocs, row["integrator"]].append(row)
        for label, integrator in EVRARD_INTEGRATORS:
            where = f"{out}/timebins/evrard/{label.replace('/', '_').replace(' ', '_')}"
            before = child_cpu()
            thermo = gravity.run_evrard(where, **EVRARD, integrator=integrator)
            cpu = child_cpu() - before
            with open(f"{where}/log.lammps") as fh:
                loop, _ = run.loop_times(fh.read())
            evrard[label].append({"N": thermo["n"], "steps": int(thermo["substeps"][-1]),
                                  "updates": float(thermo["updates"][-1]), "cpu": cpu, "loop": loop,
                                  "dE/E": analysis.energy_error(thermo)})
    sedov = [dict(row, nprocs=nprocs) for nprocs in RANKS
             for row in timebins_rows({label: samples[nprocs, label] for label in labels}, labels)]
    return dict(n=n, repeats=repeats, sedov=sedov,
                evrard=timebins_rows(evrard, [label for label, _ in EVRARD_INTEGRATORS]))


def timebins_reading(result):
    """The paragraph that reads the time-bin rows (generated)."""
    parts = []
    for nprocs in RANKS:
        rows = [r for r in result["sedov"] if r["nprocs"] == nprocs]
        said = [f"{r['integrator'][len('disph/kdk '):]} does {r['updates_ratio']:.3f} of its particle-updates "
                f"in {r['cpu_ratio']:.2f} of its CPU time (a particle-update costs {r['cost_ratio']:.1f} "
                f"particle-steps)" for r in rows[1:]]
        parts.append(f"Sedov blast, N = {rows[0]['n']}, {nprocs} rank{'s' if nprocs > 1 else ''}, against one "
                     f"step for all ({rows[0]['cpu']:.1f} s CPU): " + "; ".join(said) + ".")
    rows = [r for r in result["sedov"] if r["nprocs"] == 1]
    names = ", ".join(r["integrator"][len("disph/kdk "):] for r in rows)
    parts.append(f"R/R_smooth - 1 ({names}): " + ", ".join(f"{r['radius_error']:+.2%}" for r in rows)
                 + "; dE/E: " + ", ".join(f"{r['energy_error']:.1e}" for r in rows) + ".")
    base, binned = result["evrard"]
    parts.append(f"Evrard collapse, N = {base['n']}: the bins do {binned['updates_ratio']:.2f} of the "
                 f"particle-updates in {binned['cpu_ratio']:.2f} of the CPU time, dE/E {binned['energy_error']:.1e} "
                 f"against {base['energy_error']:.1e}.")
    return " ".join(parts)


def timebins_markdown(result, load):
    lines = ["## Individual time steps (fix disph/kdk bins)", "",
             f"The 3-D Sedov blast of `python -m sphdi.timebins_study` (SSPH, cfl 0.3, to a shock radius "
             f"of 0.3, n = {result['n']}) with one step for all (bins 0) and with time bins "
             f"(bins {BINS}, the limiter, forces for the active particles), on 1 and 2 MPI ranks, the "
             f"integrators interleaved in each of {result['repeats']} repeat(s): sub-steps, particle-updates "
             f"(the particles advanced, summed over the sub-steps) and their ratio to one step for all, "
             f"CPU (all ranks) and wall seconds of the run loop (medians), the CPU per particle-update and "
             f"its ratio to the CPU per particle-step of one step for all, the ratios of the CPU and wall "
             f"times to one step for all (medians of the per-repeat ratios), the shock radius against "
             f"that of the exact solution smoothed at the particles' h (R/R_smooth - 1) and the energy "
             f"error dE/E (max over the run); load average at the end {load}.", "",
             "| ranks | integrator | N | sub-steps | updates | / bins 0 | CPU s | wall s | CPU us per update "
             "| / per step of bins 0 | CPU / bins 0 | wall / bins 0 | R/R_smooth - 1 | dE/E |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in result["sedov"]:
        lines.append(f"| {r['nprocs']} | {r['integrator']} | {r['n']} | {r['substeps']} | {r['updates']:.4g} | "
                     f"{r['updates_ratio']:.3f} | {r['cpu']:.2f} | {r['wall']:.2f} | {r['cpu_us_per_update']:.2f} | "
                     f"{r['cost_ratio']:.2f} | {r['cpu_ratio']:.2f} | {r['wall_ratio']:.2f} | "
                     f"{r['radius_error']:+.4f} | {r['energy_error']:.2e} |")
    lines += ["", f"The Evrard collapse of `sphdi.gravity` (SSPH, direct gravity, to t = {EVRARD['t_end']}, "
              "1 rank): the CPU of the lmp process (set-up included), the wall time of the run loop, "
              "the energy error max |E - E0| / E0 over the thermo rows (every 50 sub-steps and the last).", "",
              "| integrator | N | sub-steps | updates | / bins 0 | CPU s | CPU / bins 0 | wall s | wall / bins 0 "
              "| dE/E |", "|---|---|---|---|---|---|---|---|---|---|"]
    for r in result["evrard"]:
        lines.append(f"| {r['integrator']} | {r['n']} | {r['substeps']} | {r['updates']:.4g} | "
                     f"{r['updates_ratio']:.3f} | {r['cpu']:.2f} | {r['cpu_ratio']:.2f} | {r['wall']:.2f} | "
                     f"{r['wall_ratio']:.2f} | {r['energy_error']:.2e} |")
    lines += ["", "Reading (generated): " + timebins_reading(result)]
    return "\n".join(lines) + "\n"


def footprint_run(scene, scheme, workdir, nngb, steps, variant):
    """The user's run of ``scene`` (as :func:`time_run`) as one process of its own:
    its peak resident set (kB), wall time, the time inside
    LAMMPS' run loops, LAMMPS' own count of its memory, the atoms, the ghosts and
    fix disph/h's seconds in the set-up (the list build and the h solve of step 0)."""
    import time

    os.makedirs(workdir, exist_ok=True)
    data = os.path.join(workdir, "scene.data")
    if not os.path.exists(data):
        lammps_data.write_data(data, scene)
    times, options = bench_options(scene, scheme, nngb, steps)
    if scheme == BARE:   # the atoms read, with the ghost shell of pair disph, no pair style
        cutoff = float(bare_ghost_cutoff(scene, nngb))
        script = run.header(scene, "scene.data") + f"comm_modify cutoff {cutoff!r}\nrun 0\n"
    else:
        script = variant.input_script(scene, scheme, times, options)
    with open(os.path.join(workdir, "in.footprint"), "w") as fh:
        fh.write(script)
    for name in os.listdir(workdir):
        if name.startswith("dump."):
            os.remove(os.path.join(workdir, name))
    env = dict(variant.env or os.environ, OMP_NUM_THREADS="1")
    # the wheel's lmp binary itself for every build (not this environment's Python
    # launcher), started by GNU time, which reports its peak resident set: a process
    # forked from this one would carry this process's peak in its own
    start = time.perf_counter()
    status = subprocess.run(["/usr/bin/time", "-f", "%M", "-o", "maxrss.txt", variant.executable or wheel_lmp(),
                             "-in", "in.footprint", "-nocite", "-screen", "none"], cwd=workdir, env=env).returncode
    wall = time.perf_counter() - start
    if status != 0:
        raise RuntimeError(f"the run in {workdir} failed (status {status})")
    with open(os.path.join(workdir, "maxrss.txt")) as fh:
        maxrss = int(fh.read().split()[-1])
    with open(os.path.join(workdir, "log.lammps")) as fh:
        log = fh.read()
    loop = sum(float(m[1]) for m in re.finditer(r"Loop time of ([0-9.eE+-]+)", log))
    memory = max(float(m[1]) for m in re.finditer(
        r"Per MPI rank memory allocation \(min/avg/max\) = \S+ \| \S+ \| (\S+) Mbytes", log))
    timers = [0.0, 0.0]   # fix disph/h's set-up timers in the first thermo row (pair disph)
    if scheme in ("disph", "ssph"):
        timers = [float(w) for w in next(line.split() for line in log.splitlines()
                                         if line.split()[:1] == ["0"])[-2:]]
    return dict(rss_kb=maxrss, wall=wall, loop=loop, lammps_mb=memory,
                natoms=int(re.search(r"with (\d+) atoms", log)[1]),
                nghost=float(re.search(r"Nghost:\s+(\S+)", log)[1]),
                setup_list=timers[0], setup_solve=timers[1])


# the footprint of LAMMPS alone: read_data and a run 0 of the atoms with the ghost
# atoms pair disph has at its set-up, no pair style
BARE = "read_data"


def bare_ghost_cutoff(scene, nngb):
    """The ghost cutoff of pair disph at the set-up of the user's run: 2 h_cap
    (fix disph/h's default hgrow 1.1 times the largest h of the density
    estimate) plus the neighbor skin of :func:`sphdi.run.input_script`."""
    h_max = sph.smoothing_length(np.min(scene.rho / scene.mass), scene.dimension, nngb)
    return 2 * 1.1 * h_max + 0.25 * h_max


def footprint(out, revs, sizes, repeats, steps, nngb, schemes=("disph",)):
    """Memory and set-up time of the user's run of each of ``schemes`` (SCHEMES,
    or BARE) on 1 rank at each size of ``sizes`` with each build of ``revs``
    (runs interleaved); per build and scheme the slopes over N between the
    smallest and the largest size: resident set per particle (kB) and wall time
    outside the run loops per 100k particles (s)."""
    variants = [this_tree() if rev == "." else build_commit(rev, out) for rev in revs]
    cases = [(k, scheme) for k in range(len(variants)) for scheme in schemes]
    samples = {(case, n): [] for case in cases for n in sizes}
    for _ in range(repeats):
        for n_left in sizes:
            scene = tube(n_left)
            for case in cases:
                k, scheme = case
                samples[case, n_left].append(footprint_run(
                    scene, scheme, f"{out}/footprint/{k}/{scheme.replace('/', '_')}/{n_left}", nngb, steps,
                    variants[k]))
    builds = []
    for case in cases:
        k, scheme = case
        variant = variants[k]
        rows = [{key: statistics.median(x[key] for x in samples[case, n]) for key in samples[case, n][0]}
                for n in sizes]
        for r in rows:
            r["outside"] = r["wall"] - r["loop"]
        a, b = rows[0], rows[-1]
        dn = b["natoms"] - a["natoms"]
        builds.append(dict(name=variant.name, scheme=scheme, rows=rows,
                           kb_per_particle=(b["rss_kb"] - a["rss_kb"]) / dn,
                           setup_per_100k=(b["outside"] - a["outside"]) / dn * 1e5,
                           plugin_setup_per_100k=(b["setup_list"] + b["setup_solve"]) / b["natoms"] * 1e5))
    return builds


def footprint_markdown(builds, load):
    lines = ["## Memory and set-up time (1 rank, the user's run)", "",
             f"Per build, scheme ({BARE}: the atoms read and a run 0 with pair disph's ghost atoms, "
             f"without a pair style) and N: "
             f"peak resident set of the process, LAMMPS' own count of its "
             f"memory, ghosts per atom, wall time of the process outside LAMMPS' run loops "
             f"(reading the data, the set-ups, the snapshots written between runs, the start of "
             f"the process) and fix disph/h's part of the first set-up (list build + h solve); "
             f"per build and scheme the slopes over N: kB per particle and seconds per 100k particles "
             f"(medians of the repeats, builds and schemes interleaved); load average at the end {load}.", "",
             "| build | scheme | N | peak RSS MB | LAMMPS MB | ghosts/atom | outside the loop s | "
             "fix disph/h set-up s |", "|---|---|---|---|---|---|---|---|"]
    for b in builds:
        for r in b["rows"]:
            lines.append(f"| {b['name']} | {b['scheme']} | {r['natoms']:.0f} | {r['rss_kb'] / 1024:.1f} | "
                         f"{r['lammps_mb']:.1f} | {r['nghost'] / r['natoms']:.2f} | {r['outside']:.2f} | "
                         f"{r['setup_list']:.3f} + {r['setup_solve']:.3f} |")
    lines += ["", "| build | scheme | kB per particle | outside the loop, s per 100k | fix disph/h set-up, "
              "s per 100k |", "|---|---|---|---|---|"]
    for b in builds:
        lines.append(f"| {b['name']} | {b['scheme']} | {b['kb_per_particle']:.2f} | {b['setup_per_100k']:.2f} | "
                     f"{b['plugin_setup_per_100k']:.2f} |")
    return "\n".join(lines) + "\n"


def compare(out, revs, sizes, repeats, steps, nngb, hcp_size):
    """The cost rows of pair disph (disph, ssph) with two builds of SPH-DI, the
    variants interleaved within each repeat (A B A B ...), so that a speed-up is
    the median of ratios measured side by side. ``revs``: two git revisions, "."
    for this tree."""
    variants = [this_tree() if rev == "." else build_commit(rev, out) for rev in revs]
    rows = []
    cases = [(n_left, "glass") for n_left in sizes] + [(hcp_size, "hcp")]
    for n_left, kind in cases:
        scene = tube(n_left, kind)
        for scheme in ("disph", "ssph"):
            samples = [[] for _ in variants]
            for _ in range(repeats):
                for k, variant in enumerate(variants):
                    samples[k].append(time_run(scene, scheme, f"{out}/compare/runs/{kind}{n_left}/"
                                               f"{scheme}/{k}", nngb, steps, variant=variant))
            a, b = (summary(s, samples[0], scene.n, steps) for s in samples)
            rows.append(dict(n=scene.n, lattice=kind, scheme=scheme, a=a, b=b))
    return dict(a=variants[0].name, b=variants[1].name, rows=rows)


def compare_markdown(result, load):
    lines = [f"## {result['b']} against {result['a']}", "",
             f"Microseconds per particle-step (wall and CPU of the run loop, medians of the "
             f"repeats, the two builds interleaved), the medians of the per-repeat ratios B / A "
             f"of the wall and of the CPU times (on a shared machine the CPU time is the "
             f"steadier), the split of fix disph/h, its list builds per step and h evaluations "
             f"per particle and step; load average at the end {load}.", "",
             "| N | lattice | scheme | A wall, CPU us | B wall, CPU us | B / A wall | B / A CPU | "
             "A: h solve + sums, list | B: h solve + sums, list | A builds, evals | B builds, evals |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in result["rows"]:
        a, b = r["a"], r["b"]
        lines.append(
            f"| {r['n']} | {r['lattice']} | {r['scheme']} | {a['wall_us']:.2f}, {a['cpu_us']:.2f} | "
            f"{b['wall_us']:.2f}, {b['cpu_us']:.2f} | {b['ratio']:.3f} | {b['cpu_ratio']:.3f} | "
            f"{a['split_us']['h solve + sums']:.2f}, {a['split_us']['list build']:.2f} | "
            f"{b['split_us']['h solve + sums']:.2f}, {b['split_us']['list build']:.2f} | "
            f"{a['builds_per_step']:.2f}, {a['iterations']:.3f} | {b['builds_per_step']:.2f}, "
            f"{b['iterations']:.3f} |")
    return "\n".join(lines) + "\n"


def neighbor_efficiency(out, n_sparse=600):
    """List entries / interacting pairs at a 100:1 contrast (as unittest/python/test_neighbors)."""
    rng = np.random.default_rng(8)
    n_dense = 100 * n_sparse
    x = np.r_[rng.uniform(0, 1, (n_dense, 3)) * [0.5, 1, 1],
              rng.uniform(0, 1, (n_sparse, 3)) * [0.5, 1, 1] + [0.5, 0, 0]]
    N = len(x)
    rho = np.r_[np.full(n_dense, 2.0 * n_dense), np.full(n_sparse, 2.0 * n_sparse)] / N
    sc = scenes.Scene(x, np.zeros_like(x), np.full(N, 1.0 / N), np.ones(N), rho,
                      np.r_[np.ones(n_dense, int), np.full(n_sparse, 2)],
                      ((0.0, 1.0),) * 3, 3, (True,) * 3, 5 / 3, dict(name="contrast100"))
    os.makedirs(f"{out}/contrast", exist_ok=True)
    lammps_data.write_data(f"{out}/contrast/scene.data", sc)
    lmp = sphdi.lammps()
    lmp.commands_string(f"""units lj
atom_style sph
read_data {out}/contrast/scene.data
pair_style disph disph
pair_coeff * * 1.6666666666666667
fix h all disph/h 50 hgrow 1.5
fix integrate all sph
neighbor 0.002 bin
run 0 post no""")
    entries, interacting = lmp.numpy.extract_fix("h", 0, 1, 5), lmp.numpy.extract_fix("h", 0, 1, 6)
    hmin, hmax = lmp.numpy.extract_fix("h", 0, 1, 2), lmp.numpy.extract_fix("h", 0, 1, 3)
    lmp.close()
    # what one global cutoff from the largest support would hold for a dense particle
    global_cut = (2 * hmax) ** 3 * 4 * np.pi / 3 * 2 * n_dense
    return dict(n=N, entries_per_particle=entries, interacting_per_particle=interacting,
                ratio=entries / interacting, h_ratio=hmax / hmin,
                global_cutoff_candidates_dense=global_cut)


def variants(n, option_sizes):
    """(scheme, pair disph keywords, label) of the Pareto runs at resolution n: every
    scheme, and the accuracy options of OPTIONS where n is one of ``option_sizes``."""
    plain = [(scheme, "", scheme) for scheme in SCHEMES]
    return plain + ([(scheme, extra, f"{scheme} {extra}") for scheme, extra in OPTIONS] if n in option_sizes else [])


def labels(points):
    """The schemes and options of Pareto points, in the order first run."""
    return list(dict.fromkeys(p["scheme"] for p in points))


def pareto(out, sizes, nngb, option_sizes=()):
    """Sod at several resolutions: error against wall time for each scheme (and each
    accuracy option at ``option_sizes``; a point's ``scheme`` is its label)."""
    points = []
    for n_left in sizes:
        scene = tube(n_left)
        for scheme, extra, label in variants(n_left, option_sizes):
            res = run.run(scene, scheme, [0.2], f"{out}/pareto/{n_left}/{label.replace('/', '_').replace(' ', '_')}",
                          options=run.Options(nngb=nngb, extra_pair=extra))
            snap = res.snapshots[-1]
            t = snap["time"]
            x = snap["x"]
            sol = analysis.sod_tube_exact(x, t, scene.meta)
            p = run.pressure(snap, scene)
            points.append(dict(
                scheme=label, n_left=n_left, n=scene.n, wall=res.wall, steps=res.steps,
                l1_rho=float(np.mean(np.abs(snap["c_rho"] - sol["rho"]))),
                l1_p=float(np.mean(np.abs(p - sol["p"]))),
                blip=float(analysis.contact_blip(np.abs(x), p, t, sol, 0.05))))
    return points


SQUARE_GAMMA = 1.4   # the hydrostatic square at the gamma sph/idealgas is hard-wired to
SQUARE_T = 2.0


def square_pareto(out, sizes, option_sizes=()):
    """The 2-D hydrostatic square (rho 4 | 1, P = 2.5, gamma 1.4 so that
    sph/idealgas takes part) at several resolutions, to t = 2: corner loss
    (1 - corner retention) and L1(P - 2.5) against wall time for each scheme (and
    each accuracy option at ``option_sizes``)."""
    points = []
    for n in sizes:
        sq = scenes.square(n=n, dimension=2, gamma=SQUARE_GAMMA)
        for scheme, extra, label in variants(n, option_sizes):
            res = run.run(sq, scheme, [SQUARE_T], f"{out}/square/{n}/{label.replace('/', '_').replace(' ', '_')}",
                          options=run.Options(extra_pair=extra))
            m = analysis.square_metrics_nd(sq, res.snapshots[0], res.snapshots[-1])
            points.append(dict(scheme=label, n_out=n, n=sq.n, wall=res.wall, steps=res.steps,
                               t=res.snapshots[-1]["time"], corner_loss=1.0 - m["corner_retention"],
                               p_l1=m["p_l1"]))
    return points


PARETO_PANELS = (("pareto", "l1_rho", "L1(rho)", "3-D Sod, t = 0.2"),
                 ("pareto", "blip", "contact blip", "3-D Sod, t = 0.2"),
                 ("square", "p_l1", "L1(P - 2.5)", "2-D square, t = 2"),
                 ("square", "corner_loss", "1 - corner retention", "2-D square, t = 2"))


def plots(out, results):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, len(PARETO_PANELS), figsize=(5 * len(PARETO_PANELS), 4))
    for ax, (test, key, label, title) in zip(axes, PARETO_PANELS):
        for scheme in labels(results[test]):
            pts = sorted((p for p in results[test] if p["scheme"] == scheme), key=lambda p: p["wall"])
            # a corner loss of 0 (all corners kept) is drawn at the floor of the axis; the options dashed
            ax.loglog([p["wall"] for p in pts], [max(p[key], 1e-3) for p in pts],
                      "o-" if scheme in SCHEMES else "s--", label=scheme, markersize=4 if scheme in SCHEMES else 3)
        ax.set_xlabel("wall time of the run [s]")
        ax.set_ylabel(label)
        ax.set_title(f"{title}: {label} vs cost")
        ax.legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(f"{out}/pareto.png", dpi=100)
    plt.close(fig)


def markdown(results):
    lines = ["# SPH-DI benchmarks", "", f"machine: {results['machine']}", "",
             "## Cost per particle-step (3-D Sod tube, glass, the user's run)", "",
             "Microseconds per particle and step of the run a user makes (sphdi.run's input:",
             "fix disph/dt, a snapshot about every 10-20 steps; sph/idealgas at its fixed step),",
             f"{results['steps']} steps from rest: wall and CPU of the run loop, the ratio of the wall",
             "time to that of sph/idealgas in the same repeat (median), the split by LAMMPS timer",
             "section (Modify = fix disph/h: list build + h solve and sums), builds of fix",
             "disph/h's list per step (sph/idealgas: LAMMPS' reneighborings) and the mean h",
             "evaluations per particle and step; the glass the package starts from, the hcp",
             "lattice as an extra row.", "",
             "| N | lattice | scheme | wall us | CPU us | / sph/idealgas | Pair | Modify (list + solve) | Neigh | Comm "
             "| Output | builds/step | h evals |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in results["cost"]:
        s = r["split_us"]
        evals = f"{r['iterations']:.2f}" if r["iterations"] is not None else "-"
        lines.append(f"| {r['n']} | {r['lattice']} | {r['scheme']} | {r['wall_us']:.2f} | {r['cpu_us']:.2f} | "
                     f"{r['ratio']:.2f} | {s['Pair']:.2f} | {s['Modify']:.2f} "
                     f"({s['list build']:.2f} + {s['h solve + sums']:.2f}) | "
                     f"{s['Neigh']:.2f} | {s['Comm']:.2f} | {s['Output']:.2f} | {r['builds_per_step']:.2f} | {evals} |")
    lines += ["", "## MPI", "", "| scheme | N | 1 rank [s] | 2 ranks [s] | speed-up |", "|---|---|---|---|---|"]
    for r in results["mpi"]:
        lines.append(f"| {r['scheme']} | {r['n']} | {r['wall_np1']:.2f} | {r['wall_np2']:.2f} | {r['speedup']:.2f} |")
    lines += ["", thread_markdown(results["threads"], results["load"])]
    lines += [timebins_markdown(results["timebins"], results["load"])]
    e = results["neighbors"]
    lines += ["## Neighbor list at a 100:1 contrast (3-D)", "",
              f"N = {e['n']}, h ratio {e['h_ratio']:.2f}: {e['entries_per_particle']:.1f} list entries / "
              f"{e['interacting_per_particle']:.1f} interacting pairs per particle = {e['ratio']:.2f} "
              f"(a global cutoff from the largest h would give a dense particle "
              f"~{e['global_cutoff_candidates_dense']:.0f} candidates)",
              "", "## Accuracy against cost (3-D Sod, glass, t = 0.2, gamma = 1.4)", "",
              "| scheme | N | wall [s] | steps | L1(rho) | L1(P) | blip |", "|---|---|---|---|---|---|---|"]
    for p in results["pareto"]:
        lines.append(f"| {p['scheme']} | {p['n']} | {p['wall']:.1f} | {p['steps']} | {p['l1_rho']:.4f} | "
                     f"{p['l1_p']:.4f} | {p['blip']:.3f} |")
    lines += ["", f"## Accuracy against cost (2-D hydrostatic square, t = {SQUARE_T:g}, gamma = {SQUARE_GAMMA})",
              "", "| scheme | n | N | wall [s] | steps | 1 - corner retention | L1(P - 2.5) |",
              "|---|---|---|---|---|---|---|"]
    for p in results["square"]:
        lines.append(f"| {p['scheme']} | {p['n_out']} | {p['n']} | {p['wall']:.1f} | {p['steps']} | "
                     f"{p['corner_loss']:.2f} | {p['p_l1']:.4f} |")
    return "\n".join(lines) + "\n"


def cost_at_equal_error(points, key, reference="disph"):
    """Wall time each scheme needs to reach the error `key` of the reference scheme at
    its middle resolution, from a log-log interpolation of its own (wall, error)
    points; None where the scheme's errors never get that low."""
    by_scheme = {s: sorted((p for p in points if p["scheme"] == s), key=lambda p: p["wall"])
                 for s in labels(points)}
    ref = by_scheme[reference][len(by_scheme[reference]) // 2]
    target = ref[key]
    out = {}
    for scheme, pts in by_scheme.items():
        errs = np.array([p[key] for p in pts])
        walls = np.array([p["wall"] for p in pts])
        if errs.min() > target:
            out[scheme] = None
            continue
        order = np.argsort(errs)
        out[scheme] = float(np.exp(np.interp(np.log(target), np.log(errs[order]),
                                              np.log(walls[order]))))
    return target, out


def reading(results):
    """The paragraph of doc/performance.md that reads the Pareto data."""
    lines = []
    for test, key, label, title in PARETO_PANELS:
        target, walls = cost_at_equal_error(results[test], key)
        parts = []
        for scheme in labels(results[test]):
            w = walls[scheme]
            parts.append(f"{scheme} {w:.2f} s" if w is not None else
                         f"{scheme} never reaches it at the resolutions run")
        lines.append(f"{title}: to reach the {label} that disph reaches at its middle resolution "
                     f"({target:.3g}), the runs need " + "; ".join(parts) + ".")
    return " ".join(lines)


def publish(results, markdown_text, doc, out):
    """Fill the generated block of ``doc`` (doc/performance.md) with the tables
    and the reading, and copy the Pareto plot beside it (figures/)."""
    import shutil
    from pathlib import Path

    from sphdi import docs

    figures = Path(doc).parent / "figures"
    figures.mkdir(exist_ok=True)
    shutil.copyfile(f"{out}/pareto.png", figures / "pareto.png")
    body = (markdown_text.replace("\n## ", "\n### ").replace("# SPH-DI benchmarks", "## Results of `make bench`", 1)
            + "\n![error against wall time](figures/pareto.png)\n\n### Reading of the trade (generated)\n\n"
            + results["reading"] + "\n")
    docs.fill_block(doc, "<!-- begin: written by make bench (bench/run.py --publish doc/performance.md) -->",
                    "<!-- end: written by make bench -->", body)


def write_mode(out, name, result, to_markdown):
    """The result of one of the modes --footprint, --threads, --compare: as
    OUT/NAME.json and, with the load average at the end, as OUT/NAME.md (printed)."""
    with open(f"{out}/{name}.json", "w") as fh:
        json.dump(result, fh, indent=1)
    text = to_markdown(result, " ".join(f"{x:.1f}" for x in os.getloadavg()))
    with open(f"{out}/{name}.md", "w") as fh:
        fh.write(text)
    print(text)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default="out/bench")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--nngb", type=float, default=50)
    ap.add_argument("--quick", action="store_true", help="small sizes, one repeat")
    ap.add_argument("--publish", metavar="DOC", help="fill DOC's generated block (make bench: doc/performance.md)")
    ap.add_argument("--compare", nargs=2, metavar=("REV_A", "REV_B"),
                    help="only the cost rows of pair disph with two builds of SPH-DI (git revisions, "
                         "'.' = this tree), interleaved; writes OUT/compare.json and compare.md")
    ap.add_argument("--threads", action="store_true",
                    help="only the rows of pair disph on 1 and 2 OpenMP threads (1 rank), interleaved; "
                         "writes OUT/threads.json and threads.md")
    ap.add_argument("--timebins", action="store_true",
                    help="only the rows of fix disph/kdk with time bins against one step for all (the 3-D "
                         "Sedov blast on 1 and 2 ranks, the Evrard collapse), interleaved; writes "
                         "OUT/timebins.json and timebins.md")
    ap.add_argument("--timebins-n", type=int,
                    help="particles per unit length of the Sedov blast of the time-bin rows (default 24 "
                         "with --quick, else 40)")
    ap.add_argument("--footprint", nargs="*", metavar="REV",
                    help="only the memory and set-up rows, with the builds of these git revisions "
                         "('.' = this tree, the default); writes OUT/footprint.json and footprint.md")
    ap.add_argument("--footprint-schemes", nargs="+", default=["disph"], choices=SCHEMES + (BARE,),
                    help="the schemes of --footprint (default disph; read_data: LAMMPS reading the atoms "
                         "and a run 0 with pair disph's ghost atoms, without a pair style)")
    ap.add_argument("--sizes", type=int, nargs="+", help="n_left of the glass tubes (default 24 48 192)")
    args = ap.parse_args(argv)
    out = args.out
    os.makedirs(out, exist_ok=True)
    # N grows as n_left at the fixed cross-section: the sizes span a factor 8 in N
    sizes = args.sizes or ([12, 24, 48] if args.quick else [24, 48, 192])
    repeats = 1 if args.quick else args.repeats
    if args.footprint is not None:
        return write_mode(out, "footprint", footprint(out, args.footprint or ["."], sizes, repeats,
                                                      args.steps, args.nngb, args.footprint_schemes),
                          footprint_markdown)
    # the Sedov blast of the time-bin rows: ~20 s a run at n = 40 (one step for all,
    # 1 rank, idle machine), 6 runs a repeat: make bench takes 2 repeats of them
    timebins_n = args.timebins_n or (24 if args.quick else 40)
    if args.threads:
        return write_mode(out, "threads", thread_table(out, sizes, repeats, args.steps, args.nngb),
                          thread_markdown)
    if args.timebins:
        return write_mode(out, "timebins", timebins_table(out, timebins_n, repeats), timebins_markdown)
    if args.compare:
        return write_mode(out, "compare", compare(out, args.compare, sizes, repeats, args.steps, args.nngb,
                                                  sizes[len(sizes) // 2]), compare_markdown)
    results = dict(machine=f"{os.cpu_count()} cores, {sys.platform}", nngb=args.nngb,
                   steps=args.steps)
    results["cost"] = cost_table(out, sizes, repeats, args.steps, args.nngb, sizes[len(sizes) // 2])
    results["mpi"] = mpi_table(out, sizes[-1], repeats, args.steps, args.nngb)
    results["threads"] = thread_table(out, sizes[-1:], repeats, args.steps, args.nngb)
    results["timebins"] = timebins_table(out, timebins_n, min(repeats, 2))
    results["neighbors"] = neighbor_efficiency(out, 200 if args.quick else 600)
    # the accuracy options at every size, in --quick at the middle one only
    pareto_sizes, square_sizes = ([16, 24, 32], [16, 24, 32]) if args.quick else ([24, 32, 48, 64], [24, 32, 48, 64])
    results["pareto"] = pareto(out, pareto_sizes, args.nngb, pareto_sizes[1:2] if args.quick else pareto_sizes)
    results["square"] = square_pareto(out, square_sizes, square_sizes[1:2] if args.quick else square_sizes)
    results["load"] = " ".join(f"{x:.1f}" for x in os.getloadavg())
    with open(f"{out}/results.json", "w") as fh:
        json.dump(results, fh, indent=1)
    results["reading"] = reading(results)
    with open(f"{out}/results.md", "w") as fh:
        fh.write(markdown(results) + "\n## Reading\n\n" + results["reading"] + "\n")
    plots(out, results)
    text = markdown(results)
    if args.publish:
        publish(results, text, args.publish, out)
    print(text)


if __name__ == "__main__":
    main()
