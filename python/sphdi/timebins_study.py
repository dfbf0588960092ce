"""Individual time steps on the 3-D Sedov-Taylor blast: the shock radius against the
exact solution and the cost in particle-updates (the particles advanced, summed over
the sub-steps) of fix disph/kdk with time bins and the limiter (forces for all
particles, or for the active ones only, also at half the Courant number), with time
bins and no limiter, with one step for all, and of fix sph + fix disph/dt.

    python -m sphdi.timebins_study [--n 16] [--bins 8] [--scheme ssph] [--pair-extra ...] [--out out/timebins]

DISPH with the default energy exponent k = 1 loses the Sedov blast at n >= 24 with
every integrator (negative energies of the cold gas next to the hot one: use ssph or
exponent 0.1, doc/stability.md).
"""
import argparse
import json
import os

from . import extremes, run

# (label, Options.integrator): None is fix sph + fix disph/dt
INTEGRATORS = (("fix sph + disph/dt", None), ("disph/kdk bins 0", ""),
               ("disph/kdk bins {bins} limiter 2", "bins {bins} limiter 2"),
               ("disph/kdk bins {bins} limiter no", "bins {bins} limiter no"),
               ("disph/kdk bins {bins} limiter 2 forces active", "bins {bins} limiter 2 forces active"),
               # the energy error of the bins comes from the pairs whose members are kicked
               # over different intervals: a smaller Courant number for the accuracy of
               # one step for all (the later cfl overrides that of Options)
               ("disph/kdk bins {bins} limiter 2 forces active cfl 0.15",
                "bins {bins} limiter 2 forces active cfl 0.15"))


def study(n, bins, out, scheme="ssph", pair_extra="", integrators=INTEGRATORS, nprocs=1):
    """One Sedov run per integrator (of ``integrators``: (label, keywords) as in
    INTEGRATORS, ``{bins}`` filled in) on ``nprocs`` MPI ranks; returns a list of
    dicts of the numbers (with the wall and CPU seconds of the run loop, ``loop``
    and ``cpu``, of all ranks)."""
    rows = []
    for label, integrator in integrators:
        label = label.format(bins=bins)
        keywords = None if integrator is None else integrator.format(bins=bins)
        where = os.path.join(out, label.replace(" ", "_").replace("/", "_").replace("+", ""))
        options = run.Options(integrator=keywords, extra_thermo="" if keywords is None else "f_integrate[1]")
        rec = extremes.sedov_case(3, n, scheme, pair_extra, where, options=options, nprocs=nprocs)
        row = {"integrator": label, "N": rec.N, "outcome": rec.outcome, "steps": rec.steps, "wall": rec.wall}
        row.update(rec.numbers())
        label_run = extremes.scheme_label(scheme, pair_extra).replace(" ", "_")
        log = os.path.join(where, "runs", f"sedov3d_n{n}_{label_run}", "log.lammps")
        text = ""
        if os.path.exists(log):
            with open(log) as fh:
                text = fh.read()
        row["loop"], row["cpu"] = run.loop_times(text)
        if keywords is not None and text:
            row["updates"] = float(run.parse_thermo(text, run.THERMO_NAMES + ["updates"])["updates"][-1])
        else:
            row["updates"] = float(rec.N * rec.steps)
        rows.append(row)
    return rows


def table(rows):
    head = ("| integrator | N | sub-steps | particle-updates | updates / the most | R_sim/R - 1 "
            "| L1(rho) | dE/E |")
    lines = [head, "|" + "---|" * 8]
    base = max(r["updates"] for r in rows)
    for r in rows:
        lines.append(f"| {r['integrator']} | {r['N']} | {r['steps']} | {r['updates']:.4g} | {r['updates'] / base:.3f} "
                     f"| {r.get('R_sim/R-1', float('nan')):+.3f} | {r.get('L1(rho)', float('nan')):.3f} "
                     f"| {r.get('dE/E', float('nan')):.2e} |")
    return "\n".join(lines)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=16, help="particles per unit length")
    parser.add_argument("--bins", type=int, default=8, help="the deepest bin")
    parser.add_argument("--scheme", default="ssph", choices=("ssph", "disph"))
    parser.add_argument("--pair-extra", default="", help="pair disph keywords (e.g. 'exponent 0.1')")
    parser.add_argument("--out", default="out/timebins")
    args = parser.parse_args(argv)
    rows = study(args.n, args.bins, args.out, args.scheme, args.pair_extra)
    with open(os.path.join(args.out, "timebins.json"), "w") as fh:
        json.dump(rows, fh, indent=1)
    print(table(rows))


if __name__ == "__main__":
    main()
