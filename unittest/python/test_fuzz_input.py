"""Mangled input scripts never crash or hang LAMMPS (bad input).

A small valid script that uses every keyword of pair_style disph, fix disph/h,
fix disph/dt and compute disph/atom is mangled deterministically (tokens dropped,
duplicated, swapped, truncated, replaced by extreme or malformed values, keywords
exchanged, whole lines dropped or moved) and each variant is run through the
venv's ``lmp`` in its own process with a timeout.  Every run must end either
with a LAMMPS ``ERROR`` line or with a clean finish ("Total wall time"), with
exit code >= 0 (no signal: no segfault, no abort) and within the timeout (no
hang).  ``python unittest/python/test_fuzz_input.py N`` runs N variants by hand
and prints a summary of the outcomes.
"""
import os
import random
import signal
import subprocess
import sys
import tempfile

import pytest

import sphdi

BASE = """units lj
dimension 3
atom_style sph
atom_modify map array
lattice sc 1.0
region box block 0 4 0 4 0 4
create_box 2 box
create_atoms 1 box
set group all type/fraction 2 0.5 12345
mass * 1.0
set type * sph/e 1.0
set type * sph/rho 1.0
velocity all create 0.05 4928
pair_style disph disph kernel cubic gradient tc92 viscosity 1.0 3.0 switch balsara exponent 1.0 energy integrate
pair_coeff 1 1 1.4
pair_coeff 2 2 1.6666667
fix h all disph/h 24 tol 1e-4 hmin 0.0 hgrow 1.5 maxiter 50 maxfail 0.01
fix i all sph
fix dt all disph/dt 0.3 dtmin 0.0 dtmax 0.1
compute st all disph/atom h n P rho neighbors
compute pmax all reduce max c_st[3]
thermo_style custom step dt ke pe c_pmax f_h[1]
thermo 1
run 5
"""

# lines of the plugin's commands, whose tokens after the style name are mangled
PLUGIN_PREFIXES = ("pair_style disph", "pair_coeff", "fix h all disph/h", "fix dt all disph/dt",
                   "compute st all disph/atom")
KEYWORDS = ["kernel", "gradient", "viscosity", "switch", "exponent", "tol", "hmin", "hmax", "hgrow",
            "maxiter", "maxfail", "dtmin", "dtmax", "cubic", "wendland2", "wendland4", "tc92", "exact",
            "balsara", "none", "disph", "ssph", "overflow", "clamp", "error", "kappamax", "cflcheck",
            "dumptimes", "yes", "no", "accel", "tend", "energy", "integrate", "fixed", "bogus", "h", "n",
            "P", "rho", "u", "dudt", "gradh", "vsig"]
VALUES = ["0", "-1", "1", "2", "0.5", "1e-308", "1e308", "-1e308", "1e400", "nan", "NaN", "inf", "-inf",
          "abc", "1.5.5", "0x10", "*", "-0", "100000000000000000000", "3*", "1e-5", "1000000",
          "${undefined}", "v_x", "#", "&"]
N_VARIANTS = 60
TIMEOUT = 30
WORKERS = 2


def _mangle_tokens(rng, tokens, fixed):
    """Mangle tokens[fixed:] of one command line."""
    head, tail = tokens[:fixed], tokens[fixed:]
    op = rng.randrange(8)
    if op == 0 and tail:                                   # drop a token
        del tail[rng.randrange(len(tail))]
    elif op == 1 and tail:                                 # replace by an extreme or malformed value
        tail[rng.randrange(len(tail))] = rng.choice(VALUES)
    elif op == 2 and tail:                                 # duplicate a keyword and what follows
        k = rng.randrange(len(tail))
        tail[k:k] = tail[k:k + rng.randint(1, 3)]
    elif op == 3:                                          # truncate
        tail = tail[:rng.randrange(len(tail) + 1)]
    elif op == 4 and len(tail) > 1:                        # swap two tokens
        i, j = rng.sample(range(len(tail)), 2)
        tail[i], tail[j] = tail[j], tail[i]
    elif op == 5:                                          # insert a keyword (with or without a value)
        k = rng.randrange(len(tail) + 1)
        tail[k:k] = [rng.choice(KEYWORDS)] + ([rng.choice(VALUES)] if rng.random() < 0.6 else [])
    elif op == 6 and tail:                                 # exchange a keyword
        tail[rng.randrange(len(tail))] = rng.choice(KEYWORDS)
    else:                                                  # two values at once
        for _ in range(2):
            if tail:
                tail[rng.randrange(len(tail))] = rng.choice(VALUES)
    return head + tail


def variants(n=N_VARIANTS, seed=20260614):
    """n mangled copies of BASE (deterministic)."""
    rng = random.Random(seed)
    lines = BASE.strip().splitlines()
    plugin_rows = [k for k, line in enumerate(lines) if line.startswith(PLUGIN_PREFIXES)]
    out = []
    for _ in range(n):
        mangled = list(lines)
        what = rng.random()
        if what < 0.08:                                    # drop a whole line
            del mangled[rng.choice(plugin_rows + [2, 9, 10, 11])]
        elif what < 0.14:                                  # move a plugin line to the front of the setup
            k = rng.choice(plugin_rows)
            line = mangled.pop(k)
            mangled.insert(rng.randrange(2, k + 1), line)
        elif what < 0.2:                                   # bad state of the atoms
            mangled[rng.choice([9, 10, 11])] = rng.choice(
                ["mass * 0.0", "mass * -1.0", "set type * sph/e 0.0", "set type * sph/e -2.0",
                 "set type * sph/e 1e308", "set type * sph/rho -1.0", "set type * sph/e 1e-300",
                 "set type 1 sph/e 0.0"])
        else:                                              # 1-2 mangled plugin lines
            for k in rng.sample(plugin_rows, rng.randint(1, 2)):
                tokens = mangled[k].split()
                fixed = 2 if tokens[0] == "pair_style" else (3 if tokens[0] == "pair_coeff" else 4)
                fixed = min(fixed, len(tokens))
                if tokens[0] == "pair_coeff":
                    fixed = 0 if rng.random() < 0.3 else 1
                mangled[k] = " ".join(_mangle_tokens(rng, tokens, fixed))
        out.append("\n".join(mangled) + "\n")
    return out


def _limit_memory():
    """Child processes get at most 3 GB of address space (a runaway ghost-atom
    count then fails instead of swapping the machine)."""
    import resource

    resource.setrlimit(resource.RLIMIT_AS, (3 << 30, 3 << 30))


def run_variant(script, workdir, timeout=TIMEOUT):
    """(outcome, detail): outcome is 'error', 'finished', 'crash' or 'hang'; the
    detail of an error is its ERROR line, of a finished run its WARNING lines."""
    path = os.path.join(workdir, "in.fuzz")
    with open(path, "w") as fh:
        fh.write(script)
    # the venv's lmp is a launcher that starts the real binary: run both in their own
    # process group, so a timeout ends the binary too
    proc = subprocess.Popen([sphdi.lmp_executable(), "-in", "in.fuzz", "-log", "none", "-nocite"],
                            cwd=workdir, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=_limit_memory, start_new_session=True)
    try:
        stdout, stderr = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        return "hang", f"no end after {timeout} s"
    text = stdout + stderr
    errors = [line for line in text.splitlines() if line.lstrip().startswith("ERROR")]
    if proc.returncode < 0 or proc.returncode > 128:
        return "crash", f"exit code {proc.returncode}; last output: {text[-400:]}"
    if errors:
        return "error", errors[0]
    if proc.returncode == 0 and "Total wall time" in text:
        return "finished", "\n".join(line for line in text.splitlines() if line.startswith("WARNING"))
    return "crash", f"exit code {proc.returncode} without an ERROR line; last output: {text[-400:]}"


def test_base_script_runs(tmp_path):
    outcome, detail = run_variant(BASE, str(tmp_path))
    assert outcome == "finished", detail


def test_mangled_inputs_end_with_an_error_or_finish(tmp_path):
    from concurrent.futures import ThreadPoolExecutor

    scripts = variants()

    def one(k):
        workdir = tmp_path / f"v{k % WORKERS}"
        workdir.mkdir(exist_ok=True)
        return run_variant(scripts[k], str(workdir))

    # WORKERS processes at a time, each in its own directory (k % WORKERS)
    results = []
    with ThreadPoolExecutor(WORKERS) as pool:
        for start in range(0, len(scripts), WORKERS):
            results += list(pool.map(one, range(start, min(start + WORKERS, len(scripts)))))
    counts, bad = {}, []
    for k, (outcome, detail) in enumerate(results):
        counts[outcome] = counts.get(outcome, 0) + 1
        if outcome not in ("error", "finished"):
            bad.append(f"variant {k}: {outcome}: {detail}\n--- script ---\n{scripts[k]}")
    print(counts)
    assert not bad, "\n\n".join(bad)
    assert counts.get("error", 0) > len(scripts) // 3   # the mangling does hit the parsers


# extreme values of single settings, each must also end with an ERROR or finish
EXTREMES = [
    ("hgrow 1.5", "hgrow 1e308"), ("hgrow 1.5", "hmax 1e308"), ("hgrow 1.5", "hmax 1e100"),
    ("hgrow 1.5", "hmin 1e-308"), ("tol 1e-4", "tol 1e-308"), ("maxiter 50", "maxiter 2000000000"),
    ("dtmax 0.1", "dtmax 1e-308"), ("dtmin 0.0 dtmax 0.1", "dtmin 1e308"), ("dtmin 0.0 dtmax 0.1", "dtmin 10"),
    ("viscosity 1.0 3.0", "viscosity 1e308 3"), ("exponent 1.0", "exponent 1e-308"),
    ("velocity all create 0.05", "velocity all create 1e300"), ("1.6666667", "1e308"),
    ("1.6666667", "1.0000000000000002"), ("disph/h 24", "disph/h 63.999999"), ("disph/h 24", "disph/h 10.6667"),
    ("mass * 1.0", "mass * 1e-300"), ("mass * 1.0", "mass * 1e300"), ("set type * sph/e 1.0", "set type * sph/e 1e-300"),
    ("set type * sph/e 1.0", "set type * sph/e 1e300"), ("run 5", "run 500"),
    # once problems (doc/stability.md), fixed in the plugin: a limit far above the
    # periodic box (unbounded ghost images) and an empty type range
    ("hgrow 1.5", "hmax 1e4"),
    # the end time and the neighbor checks
    ("dtmax 0.1", "dtmax 0.1 tend 1e-308"), ("dtmax 0.1", "dtmax 0.1 tend -1e308"),
    ("dtmax 0.1", "dtmax 0.1 tend 1e308"), ("dtmax 0.1", "dtmax 0.1 tend 0"),
    ("run 5", "neigh_modify every 1000 delay 1000 check no\nrun 5"),
    ("pair_coeff 1 1 1.4", "pair_coeff '' 1 1.4"),
]


@pytest.mark.parametrize("old,new", EXTREMES)
def test_extreme_values_end_with_an_error_or_finish(old, new, tmp_path):
    assert old in BASE
    outcome, detail = run_variant(BASE.replace(old, new, 1), str(tmp_path), timeout=6)
    print(new, outcome, detail)
    assert outcome in ("error", "finished"), detail


# the time integration of the SPH atoms: wrong ones stop, suspect ones warn
INTEGRATORS = [
    ("fix i all nve", "error", r"64 of 64 atoms are in no fix that integrates the internal energy "
                               r"esph \(fix sph, fix sph/stationary, fix disph/kdk, fix disph/cosmo; this run has: fix i nve\)"),
    ("", "error", r"64 of 64 atoms are in no fix that integrates .*this run has: none"),
    ("group half id 1:32\nfix i half sph\nfix n all nve", "error", r"32 of 64 atoms are in no fix"),
    ("fix i all sph\nfix n all nve", "finished",
     r"WARNING: Pair style disph: 64 atoms are time integrated by more than one fix \(fix i sph, "
     r"fix n nve\)"),
    ("fix i all sph\nfix s all sph/stationary", "finished",
     r"WARNING: Pair style disph: 64 atoms have their internal energy esph integrated by more than "
     r"one fix \(fix i sph, fix s sph/stationary\)"),
]


@pytest.mark.parametrize("integrate,outcome,message", INTEGRATORS)
def test_time_integration_without_esph_stops_and_double_integration_warns(
        integrate, outcome, message, tmp_path):
    import re

    script = BASE.replace("fix i all sph\n", integrate + "\n", 1)
    found, detail = run_variant(script, str(tmp_path))
    assert found == outcome, detail
    assert re.search(message, detail), detail
    assert outcome == "error" or detail.count("WARNING: Pair style disph") == 1    # once in 5 steps


if __name__ == "__main__":
    n = int(sys.argv[1]) if len(sys.argv) > 1 else N_VARIANTS
    seed = int(sys.argv[2]) if len(sys.argv) > 2 else 20260614
    summary = {}
    with tempfile.TemporaryDirectory() as tmp:
        for k, script in enumerate(variants(n, seed)):
            outcome, detail = run_variant(script, tmp)
            summary.setdefault(outcome, []).append(k)
            if outcome in ("crash", "hang"):
                print(f"=== variant {k}: {outcome}: {detail}\n{script}")
            elif outcome == "error" and "--errors" in sys.argv:
                print(k, detail)
    print({key: len(v) for key, v in summary.items()})
