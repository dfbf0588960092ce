"""The cost per particle-step of this tree against the code the work on the glass
started from (commit d7e5187, 2026-12-14), interleaved in one run.

    python bench/against_start.py [--sizes 24 48 192] [--repeats 3] [--to-end] [--out out/bench]

bench/run.py --compare cannot take that commit: its run layer predates the keywords
the bench's input uses.  Both builds therefore run this tree's input (the user's run
of bench/run.py: fix disph/dt, a snapshot about every 10 steps), from which the
commands the old build does not know are removed for it: fix disph/dt's *tend*
(the old run ends at the step count, or with --to-end on fix halt at the same
time), the named per-particle quantities of compute disph/atom and their dump
columns, fix disph/h's timers in the thermo row.  Everything else, the defaults
of every style included, is each build's own; both write the same binary
snapshots (the old build without the 5 named columns).

Steps: the bench's 20 (default) or, with --to-end, the whole run to t = 0.2.
Writes OUT/against_start.json and .md (printed).
"""
import argparse
import dataclasses
import os
import re
import statistics
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import run as bench  # noqa: E402  (bench/run.py)
from sphdi import run  # noqa: E402

START = "d7e5187"
T_END = 0.2


def old_input(text):
    """This tree's input without what the starting point's styles do not know."""
    text = re.sub(r" tend [0-9.eE+-]+", "", text)
    named = re.search(r"^compute named .*\n", text, re.M)
    if named:
        text = text.replace(named.group(0), "")
        text = re.sub(r" colname c_named\[\d+\] \S+", "", text)
        text = re.sub(r" c_named\[\d+\]", "", text)
    text = text.replace(f" {bench.TIMERS}", "")
    if "\nrun 100000000" in text:    # --to-end: the old build stops on fix halt at T_END
        text = text.replace("\nrun 100000000", f"\nfix stop all halt 1 v_t >= {T_END!r} error continue"
                            "\nrun 100000000")
    return text


@dataclasses.dataclass
class StartBuild(bench.Variant):
    def input_script(self, scene, scheme, times, options):
        return old_input(run.input_script(scene, scheme, times, "scene.data", options))


def one_run(scene, variant, workdir, steps, to_end):
    """Loop and CPU seconds and the step count of one run (bench.time_run's run,
    or with ``to_end`` the run to T_END)."""
    if not to_end:
        return dict(bench.time_run(scene, "disph", workdir, 50, steps, variant=variant), steps=steps)
    os.makedirs(workdir, exist_ok=True)
    data = os.path.join(workdir, "scene.data")
    if not os.path.exists(data):
        bench.lammps_data.write_data(data, scene)
    times, options = bench.bench_options(scene, "disph", 50, steps)
    # the bench's snapshot interval, rounded so that T_END is the last output time
    count = max(1, round(T_END / times[0]))
    times = [T_END * k / count for k in range(1, count + 1)]
    options = dataclasses.replace(options, steps=None, thermo_every=1000)
    run.run_script(variant.input_script(scene, "disph", times, options), workdir, "in.bench",
                   executable=variant.executable, env=variant.env).check(workdir)
    with open(os.path.join(workdir, "log.lammps")) as fh:
        log = fh.read()
    loop = list(re.finditer(r"Loop time of ([0-9.eE+-]+) on \d+ procs for (\d+) steps", log))[-1]
    cpu_use = float(re.search(r"([0-9.]+)% CPU use", log[loop.end():]).group(1))
    seconds = float(loop.group(1))
    return dict(loop=seconds, cpu=seconds * cpu_use / 100, steps=int(loop.group(2)))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default="out/bench")
    ap.add_argument("--sizes", type=int, nargs="+", default=[24, 48, 192])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--to-end", action="store_true", help=f"the whole run to t = {T_END}")
    args = ap.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    built = bench.build_commit(START, args.out)
    variants = [StartBuild(built.name, built.executable, built.env), bench.this_tree()]
    rows = []
    for n_left in args.sizes:
        scene = bench.tube(n_left)
        samples = [[], []]
        for _ in range(args.repeats):
            for k, variant in enumerate(variants):
                where = f"{args.out}/against_start/{'end' if args.to_end else 'steps'}{n_left}/{k}"
                samples[k].append(one_run(scene, variant, where, args.steps, args.to_end))
        cost = [statistics.median(bench.per_particle_step(x["cpu"], scene.n, x["steps"]) for x in s)
                for s in samples]
        ratios = [b["cpu"] / b["steps"] / (a["cpu"] / a["steps"]) for a, b in zip(*samples)]
        rows.append(dict(n=scene.n, steps=samples[1][0]["steps"], start_us=cost[0], this_us=cost[1],
                         ratio=statistics.median(ratios), ratios=ratios))
    result = dict(start=variants[0].name, to_end=args.to_end, rows=rows)
    bench.write_mode(args.out, "against_start", result, markdown)


def markdown(result, load):
    steps = f"the whole run to t = {T_END}" if result["to_end"] else "the bench's steps"
    lines = [f"## This tree against {result['start']} ({steps})", "",
             "CPU microseconds per particle-step of the run loop, pair disph disph, 1 rank, medians "
             f"of the interleaved repeats and of their ratios; load average at the end {load}.", "",
             "| N | steps | start CPU us | this CPU us | this / start | per repeat |", "|---|---|---|---|---|---|"]
    for r in result["rows"]:
        lines.append(f"| {r['n']} | {r['steps']} | {r['start_us']:.2f} | {r['this_us']:.2f} | {r['ratio']:.3f} | "
                     + ", ".join(f"{x:.3f}" for x in r["ratios"]) + " |")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main()
