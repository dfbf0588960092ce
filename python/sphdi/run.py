"""Run a scene with one of the three schemes through LAMMPS.

Every run is a real LAMMPS input script written next to its data file, so a user
can read it and rerun it by hand (``lmp -in in.run``).  It runs as this
environment's ``lmp`` whose log is followed: a progress bar of the simulated time,
and the LAMMPS warnings, each printed once with its count.  Schemes:

- ``disph``:        pair_style disph disph  + fix disph/h + fix sph + fix disph/dt
                    (or, with Options.integrator, fix disph/kdk: time bins)
- ``ssph``:         pair_style disph ssph   (the same, standard grad-h SPH)
- ``sph/idealgas``: LAMMPS' SPH package, hybrid/overlay sph/rhosum 1 sph/idealgas,
                    one kernel cutoff per type pair, a fixed time step.
"""
import dataclasses
import hashlib
import json
import math
import os
import re
import subprocess
import sys
import time
from fractions import Fraction

import numpy as np

from . import lammps_data, sph

SCHEMES = ("disph", "ssph", "sph/idealgas")


@dataclasses.dataclass
class Options:
    """Scheme parameters of a run; every field has a default.

    Attributes
    ----------
    nngb : float or None
        Target neighbor number of fix disph/h (and of the kernel cutoffs of
        sph/idealgas); None: 50 in 3-D, 20 in 2-D.
    cfl : float
        Courant factor of fix disph/dt (sph/idealgas: of its fixed time step).
    viscosity : (float, float)
        ALPHA and BETA of the artificial viscosity of pair disph.
    switch : str
        Viscosity switch of pair disph: "none", "balsara", "mm97" or "cd10"
        (the words after the keyword switch; e.g. "mm97 alpha_min 0.05").
    kernel : str
        Kernel of pair disph: "cubic", "wendland2" or "wendland4".
    idealgas_alpha : float
        The viscosity nu of pair sph/idealgas.
    thermo_every : int
        Steps between two thermo rows (they also drive the progress bar).
    extra_fix_h : str
        Keywords appended to the fix disph/h line (e.g. "hmax 2 cflcheck 0.5").
    extra_pair : str
        Keywords appended to the pair_style disph line (e.g. "gradient exact").
    extra_columns : str
        Per-atom quantities dumped besides id type x y z vx vy vz c_rho c_e
        (e.g. "fx fy fz c_st[3]", c_st being compute disph/atom).
    gravity : sphdi.gravity.Gravity or None
        Softened self-gravity added to pair disph (pair grav/cut, or grav/long
        with PPPM or MSM); None: no gravity.
    progress : bool or None
        Progress bar of the simulated time with an estimate of the time left
        (on stderr): None shows it when stderr is a terminal, True always,
        False never.
    steps : int or None
        Run this many steps instead of up to the last output time (benchmarks:
        a fixed amount of work; the dumps still follow the output times).
    extra_thermo : str
        Thermo quantities appended to the thermo row (e.g. "f_h[8] f_h[9]",
        fix disph/h's timers); :func:`parse_thermo` reads the leading columns.
    integrator : str or None
        None: fix sph with fix disph/dt (pair disph); else fix disph/kdk with these
        keywords after its cfl and tend (e.g. "bins 8 limiter 2", or "" for one
        step for all particles). Its fix ID is ``integrate`` (f_integrate[1] counts
        the particle-updates).
    """

    nngb: float = None
    cfl: float = 0.3
    viscosity: tuple = (1.0, 3.0)
    switch: str = "none"
    kernel: str = "cubic"
    idealgas_alpha: float = 1.0
    thermo_every: int = 10
    extra_fix_h: str = ""
    extra_pair: str = ""
    extra_columns: str = ""
    gravity: object = None
    progress: bool = None
    steps: int = None
    extra_thermo: str = ""
    integrator: str = None


@dataclasses.dataclass
class Result:
    """What :func:`run` read back from its run directory.

    Attributes
    ----------
    scheme : str
        The scheme of the run (one of SCHEMES).
    snapshots : list of dict
        The snapshot at t = 0, then the first one at or after each output time:
        dicts of :func:`sphdi.lammps_data.read_dump` (arrays x, y, z, vx, vy,
        vz, c_rho (density), c_e (internal energy m u), type, id, the named
        quantities NAMED (h, n, P, rho, u), the extra_columns; ``time``; ``file``, the dump it came from).
        :func:`sphdi.analysis.snapshot` turns one into named fields.
    thermo : dict
        Columns step, time, dt, ke, ethermal, etotal of every thermo row.
    wall : float
        Wall-clock time of the LAMMPS run in seconds.
    steps : int
        The last time step.
    workdir : str
        The run directory: scene.data, in.run, log.lammps and the dumps.
    warnings : dict
        The distinct LAMMPS warnings of the log, {text of the first occurrence:
        number of occurrences}; occurrences that differ only in their numbers
        (step, value) count as the same warning.
    """

    scheme: str
    snapshots: list
    thermo: dict
    wall: float
    steps: int
    workdir: str
    warnings: dict = dataclasses.field(default_factory=dict)


class LammpsError(RuntimeError):
    """A LAMMPS run stopped with an error (the message is its ERROR line)."""


def _num(value):
    """A number as LAMMPS reads it back exactly."""
    return repr(float(value))


def neighbor_number(scene, options):
    """The neighbor number of a run of ``scene`` with ``options``."""
    return options.nngb if options.nngb is not None else sph.default_nngb(scene.dimension)


def idealgas_cutoffs(scene, nngb):
    """Kernel cutoff H_t of pair sph/idealgas per type, so that a particle of type t
    in its own region sees ~nngb neighbors: V_D H^D n_t = nngb; cross pairs use the
    mean. The cutoff is the whole support of the Lucy kernel (W = 0 at r = H)."""
    cut = {}
    for t in np.unique(scene.type):
        n = np.median(scene.rho[scene.type == t] / scene.mass[scene.type == t])
        cut[int(t)] = (nngb / (sph.ball_volume(scene.dimension) * n)) ** (1 / scene.dimension)
    return cut


def idealgas_timestep(scene, options):
    """The fixed step of a pair sph/idealgas run: the CFL number of ``options`` on
    the smallest kernel cutoff with the largest sound speed."""
    c = np.sqrt(scene.gamma * (scene.gamma - 1) * scene.u).max()
    return options.cfl * min(idealgas_cutoffs(scene, neighbor_number(scene, options)).values()) / (3.0 * c)


def steps_to(t_end, dt):
    """The number of steps of the fixed length ``dt`` after which the time, as
    LAMMPS sums it (step count times dt), first reaches ``t_end`` (to 1e-12)."""
    threshold = t_end * (1 - 1e-12)
    n = max(1, math.ceil(threshold / dt))
    while (n - 1) * dt >= threshold and n > 1:
        n -= 1
    while n * dt < threshold:
        n += 1
    return n


def header(scene, data_file, gravity=None):
    bnd = " ".join("p" if p else "f" for p in scene.periodic)
    # the charge of grav/long's kspace solver (pair grav/long sets it from the mass)
    style = "sph" if gravity is None else "hybrid sph charge"
    return f"""# SPH-DI run: scene {scene.meta.get('name', '')}
units lj
dimension {scene.dimension}
boundary {bnd}
atom_style {style}
atom_modify map array
read_data {data_file}
"""


def type_gammas(scene):
    """{type: gamma} of every particle type of the scene."""
    return {int(t): scene.gamma_of_type(t) for t in np.unique(scene.type)}


def gamma_coeffs(gammas, substyle=""):
    """The pair_coeff lines of pair disph for {type: gamma}: ``* *`` with the first
    type's gamma (pair hybrid needs every type pair assigned), then one line per
    further type when the gases differ."""
    words = f"{substyle} " if substyle else ""
    types = sorted(gammas)
    lines = [f"pair_coeff * * {words}{_num(gammas[types[0]])}\n"]
    if len(set(gammas.values())) > 1:
        lines += [f"pair_coeff {t} {t} {words}{_num(gammas[t])}\n" for t in types[1:]]
    return "".join(lines)


def _scheme_block(scene, scheme, options, t_end=None):
    """Pair, fixes and time step of ``scheme``; fix disph/dt ends the run at
    ``t_end`` (sph/idealgas: the step count of :func:`input_script`)."""
    neighbors = neighbor_number(scene, options)
    if scheme in ("disph", "ssph"):
        alpha, beta = options.viscosity
        h0 = sph.smoothing_length(np.min(scene.rho / scene.mass), scene.dimension, neighbors)
        extra = f" {options.extra_pair}" if options.extra_pair else ""
        keywords = f"kernel {options.kernel} viscosity {alpha} {beta} switch {options.switch}{extra}"
        gammas = type_gammas(scene)
        if options.gravity is None:
            pairs = f"pair_style disph {scheme} {keywords}\n" + gamma_coeffs(gammas)
        else:
            from . import gravity

            pairs = gravity.pair_block(gravity.disph_substyle(scheme, keywords), gammas, options.gravity)
        tend = "" if t_end is None else f" tend {_num(t_end)}"
        if options.integrator is None:
            integrate = f"fix integrate all sph\nfix dt all disph/dt {options.cfl}{tend}"
        else:
            integrate = f"fix integrate all disph/kdk cfl {options.cfl}{tend} {options.integrator}"
        return f"""{pairs}fix h all disph/h {neighbors} {options.extra_fix_h}
{integrate}
compute st all disph/atom
timestep {_num(0.1 * h0)}
neighbor {_num(0.25 * h0)} bin
"""
    if scheme == "sph/idealgas":
        if any(abs(g - 1.4) > 1e-12 for g in type_gammas(scene).values()):
            raise ValueError(f"pair sph/idealgas is hard-wired to gamma = 1.4, the scene has "
                             f"{sorted(set(type_gammas(scene).values()))}")
        if options.gravity is not None:
            raise ValueError("gravity is added to pair disph only, not to sph/idealgas")
        cut = idealgas_cutoffs(scene, neighbors)
        lines = ["pair_style hybrid/overlay sph/rhosum 1 sph/idealgas"]
        types = sorted(cut)
        for i in types:
            for j in types:
                if j < i:
                    continue
                H = 0.5 * (cut[i] + cut[j])
                lines.append(f"pair_coeff {i} {j} sph/rhosum {_num(H)}")
                lines.append(f"pair_coeff {i} {j} sph/idealgas {_num(options.idealgas_alpha)} {_num(H)}")
        lines += ["fix integrate all sph", f"timestep {_num(idealgas_timestep(scene, options))}",
                  f"neighbor {_num(0.1 * min(cut.values()))} " + ("multi" if len(types) > 1 else "bin")]
        return "\n".join(lines) + "\n"
    raise ValueError(f"unknown scheme {scheme!r}; expected one of {SCHEMES}")


def input_script(scene, scheme, times, data_file="scene.data", options=None):
    """The LAMMPS input that runs ``scene`` with ``scheme`` and dumps at ``times``."""
    options = options or Options()
    t_end = max(times) if times else None
    text = header(scene, data_file, options.gravity) + _scheme_block(scene, scheme, options, t_end)
    if options.gravity is None:
        energy = "variable etotal equal ke+c_ethermal\n"
    else:  # with the gravitational potential energy
        energy = "compute epot all pe\nvariable etotal equal ke+c_ethermal+c_epot\n"
    extra_thermo = f" {options.extra_thermo}" if options.extra_thermo else ""
    text += f"""compute rho all sph/rho/atom
compute e all sph/e/atom
compute ethermal all reduce sum c_e
variable t equal time
{energy}thermo_style custom step v_t dt ke c_ethermal v_etotal{extra_thermo}
thermo_modify norm no flush yes
thermo {options.thermo_every}
neigh_modify every 1 delay 0 check yes{_neigh_keywords(scene, options)}
"""
    named, references = _named_quantities(scene, scheme, options)
    text += named
    columns = "id type x y z vx vy vz c_rho c_e " + " ".join(references)
    if options.extra_columns:
        columns += f" {options.extra_columns}"
    colnames = " ".join(f"colname {ref} {name}" for ref, name in zip(references, NAMED))
    # LAMMPS' binary dumps (file names ending in .bin): the doubles as they are,
    # written without formatting, which took 8 % of a step of the bench's run with a
    # snapshot every 10 steps as text (sphdi.lammps_data.read_dump reads both forms)
    modify = f"time yes {colnames}"
    if not times:   # the snapshot at t = 0 only
        return text + f"run 0 post no\nwrite_dump all custom {INITIAL_DUMP} {columns} modify {modify}\n"
    # one continuous run: its dump writes the snapshot at t = 0 at the run's set-up
    # (dump.t.0.bin); fix disph/dt (pair disph) ends a step on every multiple of the dump
    # interval, so each snapshot is at its time exactly (sph/idealgas, with a fixed
    # step, dumps on the first step at or after it: the dump's TIME says when).  The
    # tend of fix disph/dt and of fix disph/kdk ends the run on the last output time
    # and prints the thermo row of that step; sph/idealgas runs the steps that reach it
    steps = options.steps or 100000000
    if scheme == "sph/idealgas":
        steps = min(steps, steps_to(t_end, idealgas_timestep(scene, options)))
    return text + f"""dump snap all custom 1 {TIME_DUMPS} {columns}
dump_modify snap every/time {_num(output_interval(times))} {modify}
run {steps}
"""


# the per-particle quantities every snapshot carries by name (dump_modify colname):
# smoothing length (half the kernel support), number density, pressure, mass density,
# specific internal energy
NAMED = ("h", "n", "P", "rho", "u")


def _named_quantities(scene, scheme, options):
    """The commands that define NAMED for ``scheme`` and their dump references.
    pair disph: compute disph/atom; sph/idealgas: atom-style variables of its rho and
    esph, with h half the cutoff of a type with itself (its Lucy kernel's support)."""
    if scheme in ("disph", "ssph"):
        keywords = " ".join(NAMED)
        return f"compute named all disph/atom {keywords}\n", [f"c_named[{k + 1}]" for k in range(len(NAMED))]
    cutoffs = sorted(idealgas_cutoffs(scene, neighbor_number(scene, options)).items())
    half_cut = "+".join(f"(type=={t})*{_num(0.5 * H)}" for t, H in cutoffs)
    text = f"""variable h atom {half_cut}
variable n atom c_rho/mass
variable u atom c_e/mass
variable P atom ({_num(scene.gamma)}-1)*c_rho*v_u
variable rho atom c_rho
"""
    return text, [f"v_{name}" for name in NAMED]


def _neigh_keywords(scene, options):
    if options.gravity is None:
        return ""
    from . import gravity

    return gravity.neigh_keywords(options.gravity, scene.n)


def output_interval(times):
    """The largest interval of which every output time is a multiple (to 1e-9)."""
    fractions = [Fraction(t).limit_denominator(10 ** 9) for t in times]
    if any(f <= 0 or abs(float(f) - t) > 1e-9 * t for f, t in zip(fractions, times)):
        raise ValueError(f"output times must be positive and rational to 1e-9, got {times}")
    common = math.lcm(*(f.denominator for f in fractions))
    return math.gcd(*(int(f * common) for f in fractions)) / common


THERMO_NAMES = ["step", "time", "dt", "ke", "ethermal", "etotal"]


class _ThermoRows:
    """The thermo rows of a LAMMPS log, fed one line at a time: the rows of
    numbers between a thermo header ("Step ...") and its run's "Loop time"
    line; other lines inside a run (warnings, fix halt's message) are skipped."""

    def __init__(self):
        self.header = None

    def feed(self, line):
        """The row of floats ``line`` is (None if it is none)."""
        words = line.split()
        if words[:1] == ["Step"]:
            self.header = words
        elif words[:2] == ["Loop", "time"]:
            self.header = None
        elif self.header and len(words) == len(self.header):
            try:
                return [float(w) for w in words]
            except ValueError:
                pass
        return None


def parse_thermo(log_text, names=THERMO_NAMES):
    """The thermo columns ``names`` (the leading ones of the row) of every run of
    a LAMMPS log whose thermo header starts "Step v_t", concatenated; {} when the
    log has no such rows."""
    reader, rows = _ThermoRows(), []
    for line in log_text.splitlines():
        row = reader.feed(line)
        if row is not None and reader.header[:2] == ["Step", "v_t"] and len(row) >= len(names):
            rows.append(row[:len(names)])
    if not rows:
        return {}
    data = np.array(rows)
    return {n: data[:, k] for k, n in enumerate(names)}


def loop_times(log_text):
    """(wall, CPU) seconds of the run loops of a LAMMPS log, summed over its runs:
    LAMMPS' "Loop time" and, from its "% CPU use" (the mean over the ranks of CPU
    over wall time), the CPU time of all ranks; CPU None when a run printed no
    summary (``run N post no``)."""
    wall, cpu = 0.0, 0.0
    for m in re.finditer(r"Loop time of ([0-9.eE+-]+) on (\d+) procs.*((?:\n.*){3})", log_text):
        loop = float(m.group(1))
        wall += loop
        use = re.search(r"^([0-9.]+)% CPU use", m.group(3), re.M)
        cpu = None if use is None or cpu is None else cpu + loop * int(m.group(2)) * float(use.group(1)) / 100.0
    return wall, cpu


_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


class WarningCount:
    """The WARNING lines of a LAMMPS log, counted: lines that differ only in
    their numbers (a step, a value) are the same warning."""

    def __init__(self):
        self.first = {}     # the line with its numbers masked -> first occurrence
        self.count = {}

    def feed(self, line):
        if line.startswith("WARNING"):
            key = _NUMBER.sub("#", line.strip())
            self.first.setdefault(key, line.strip())
            self.count[key] = self.count.get(key, 0) + 1

    def as_dict(self):
        """{text of the first occurrence: count}, in the order of first occurrence."""
        return {self.first[k]: self.count[k] for k in self.first}

    @property
    def total(self):
        return sum(self.count.values())


def log_warnings(log_text):
    """{first occurrence: count} of the distinct warnings of a LAMMPS log."""
    counter = WarningCount()
    for line in log_text.splitlines():
        counter.feed(line)
    return counter.as_dict()


def print_warnings(warnings, file=None):
    """Print each distinct warning once with its count."""
    file = file or sys.stderr
    for text, count in warnings.items():
        print(f"LAMMPS {text}" + (f"  [{count} times]" if count > 1 else ""), file=file)


def _error_line(log_text):
    errors = [line.strip() for line in log_text.splitlines() if line.startswith("ERROR")]
    return errors[-1] if errors else None


def _progress_bar(progress, t_end, label):
    """A tqdm bar of the simulated time (None when off: ``progress`` False, or
    None and stderr not a terminal)."""
    if not (sys.stderr.isatty() if progress is None else progress):
        return None
    from tqdm import tqdm

    if t_end:
        fmt = "{desc}{percentage:3.0f}%|{bar}| t = {n:.6g}/{total:.6g} [{elapsed}<{remaining}]{postfix}"
    else:
        fmt = "{desc}t = {n:.6g} [{elapsed}]{postfix}"
    return tqdm(total=t_end, desc=f"{label}: " if label else "", bar_format=fmt, file=sys.stderr,
                dynamic_ncols=True, mininterval=0.5)


class _LogFollower:
    """Reads a log file as LAMMPS writes it: the simulated time of its thermo
    rows (column v_t or Time) moves ``bar``; warnings are counted."""

    def __init__(self, path, bar):
        self.path, self.bar = path, bar
        self.rows, self.warnings = _ThermoRows(), WarningCount()
        self.offset, self.partial, self.time = 0, "", None

    def poll(self, final=False):
        try:
            with open(self.path) as fh:
                fh.seek(self.offset)
                text = fh.read()
                self.offset = fh.tell()
        except FileNotFoundError:
            return
        lines = (self.partial + text).split("\n")
        self.partial = "" if final else lines.pop()
        for line in lines:
            self._line(line)

    def _line(self, line):
        self.warnings.feed(line)
        row = self.rows.feed(line)
        column = next((k for k, w in enumerate(self.rows.header or ()) if w in ("v_t", "Time")), None)
        if row is not None and column is not None:
            self.time = row[column]
            if self.bar is not None:
                self.bar.update(self.time - self.bar.n)
        if self.bar is not None and line.startswith("WARNING"):
            self.bar.set_postfix_str(f"{self.warnings.total} warnings", refresh=False)


@dataclasses.dataclass
class Process:
    """How one LAMMPS process ended.

    Attributes
    ----------
    returncode : int
        Its exit status (the kill signal, negative, after a timeout).
    wall : float
        Wall-clock time in seconds.
    error : str or None
        The last ERROR line of its log (or the timeout, or the end of stderr when
        the log has none); None for a run that ended well.
    output : str
        The end of what it wrote to stderr.
    warnings : dict
        {first occurrence: count} of its log's distinct warnings.
    cached : bool
        True when it was not run but read from a :class:`RunCache`.
    """

    returncode: int
    wall: float
    error: str = None
    output: str = ""
    warnings: dict = dataclasses.field(default_factory=dict)
    cached: bool = False

    def check(self, where=""):
        """The wall time; raises :class:`LammpsError` with the error when the run failed."""
        if self.returncode != 0:
            raise LammpsError(f"{self.error or f'exit status {self.returncode}'}" + (f" (in {where})" if where else ""))
        return self.wall


def _sha1(path):
    with open(path, "rb") as fh:
        return hashlib.sha1(fh.read()).hexdigest()


class RunCache:
    """Finished runs kept in their directories, to read back instead of rerunning.

    A run directory holds its input script, its data file and, once LAMMPS has
    ended, :attr:`FILE` with how it ended and the digests of the two.  A later run
    of the same script with the same data file in that directory is answered from
    it.  Off unless a cache is passed (a rebuilt plugin changes the results
    without changing the input): ``python -m sphdi validate|extremes --reuse``.
    """

    FILE = "run.json"

    def __init__(self, data_file="scene.data"):
        self.data_file = data_file

    def _digests(self, workdir, script_name):
        data = os.path.join(workdir, self.data_file)
        return {"script": _sha1(os.path.join(workdir, script_name)),
                "data": _sha1(data) if os.path.exists(data) else None}

    def lookup(self, workdir, script_name):
        """The :class:`Process` of the earlier run of this script and data file, or None."""
        try:
            with open(os.path.join(workdir, self.FILE)) as fh:
                saved = json.load(fh)
            if saved.pop("digests") != self._digests(workdir, script_name):
                return None
            return Process(**dict(saved, cached=True))
        except (OSError, ValueError, KeyError, TypeError):
            return None

    def store(self, workdir, script_name, process):
        with open(os.path.join(workdir, self.FILE), "w") as fh:
            json.dump(dict(dataclasses.asdict(process), output=process.output[-4000:],
                           digests=self._digests(workdir, script_name)), fh)

    def forget(self, workdir):
        """Drop the record of the run in ``workdir`` (its outputs are incomplete)."""
        path = os.path.join(workdir, self.FILE)
        if os.path.exists(path):
            os.remove(path)


def launch(script, workdir, nprocs=1, executable=None, progress=None, t_end=None, label="", env=None,
           timeout=None):
    """Run the input file ``script`` in ``workdir`` as ``[mpirun -np nprocs]
    executable`` (default: this environment's lmp), log in log.lammps; ``env``:
    the environment of the process (default: this one's); ``timeout``: seconds
    after which the process is killed (None: no limit).

    While it runs the log is followed: a progress bar of the simulated time up
    to ``t_end`` (``progress`` as in :class:`Options`); when it ends each
    distinct warning is printed once with its count (stderr).  Returns the
    :class:`Process` (a failed run is returned, not raised: see :func:`execute`)."""
    log_path = os.path.join(workdir, "log.lammps")
    if os.path.exists(log_path):   # a previous run's log would be followed
        os.remove(log_path)
    binary = os.path.dirname(sys.executable)
    cmd = [executable or os.path.join(binary, "lmp"), "-in", script, "-log", "log.lammps", "-nocite",
           "-screen", "none"]
    if nprocs > 1:
        cmd = [os.path.join(binary, "mpirun"), "-np", str(nprocs)] + cmd
    bar = _progress_bar(progress, t_end, label)
    follower = _LogFollower(log_path, bar)
    start = time.perf_counter()
    timed_out = False
    try:
        process = subprocess.Popen(cmd, cwd=workdir, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                   env=env)
        while process.poll() is None:
            follower.poll()
            if timeout is not None and time.perf_counter() - start > timeout:
                process.kill()
                process.wait()
                timed_out = True
                break
            time.sleep(0.2)
        stderr = process.stderr.read().decode(errors="replace")
        follower.poll(final=True)
    finally:
        if bar is not None:
            bar.close()
    wall = time.perf_counter() - start
    warnings = follower.warnings.as_dict()
    print_warnings(warnings)
    error = None
    if timed_out:
        error = f"ERROR: timeout after {timeout} s"
    elif process.returncode != 0:
        with open(log_path) if os.path.exists(log_path) else open(os.devnull) as fh:
            error = _error_line(fh.read()) or stderr.strip() or None
    return Process(process.returncode, wall, error, stderr[-4000:], warnings)


def execute(script, workdir, nprocs=1, executable=None, progress=None, t_end=None, label="",
            env=None, timeout=None):
    """:func:`launch`, for a run that must succeed: returns the wall time in
    seconds; a run that stops with an error raises :class:`LammpsError` with the
    ERROR line of the log."""
    return launch(script, workdir, nprocs, executable, progress, t_end, label, env,
                  timeout).check(os.path.join(workdir, script))


def run_script(text, workdir, script_name="in.run", cache=None, stale=(), **launch_options):
    """Write the input ``text`` as ``workdir/script_name`` and run it (its data
    file must be in ``workdir`` already), unless ``cache`` (a :class:`RunCache`)
    holds this very run.  Before a run the outputs of an earlier one (dump.*,
    the log and the files named in ``stale``) are removed.  ``launch_options``:
    those of :func:`launch`.  Returns the :class:`Process`."""
    os.makedirs(workdir, exist_ok=True)
    path = os.path.join(workdir, script_name)
    if cache is not None and os.path.exists(path):
        with open(path) as fh:
            same = fh.read() == text
        earlier = cache.lookup(workdir, script_name) if same else None
        if earlier is not None:
            return earlier
    for name in os.listdir(workdir):
        if name.startswith("dump.") or name in ("log.lammps", RunCache.FILE) + tuple(stale):
            os.remove(os.path.join(workdir, name))
    with open(path, "w") as fh:
        fh.write(text)
    process = launch(script_name, workdir, **launch_options)
    if cache is not None:
        cache.store(workdir, script_name, process)
    return process


def run(scene, scheme, times, workdir, nprocs=1, options=None, cache=None):
    """Run ``scene`` with ``scheme`` through LAMMPS and read it back (a
    :class:`Result`).  ``times``: the output times (the run ends at the last);
    ``options``: an :class:`Options`.  nprocs > 1 runs ``mpirun -np nprocs lmp``.
    Writes scene.data, in.run, log.lammps and the dumps into ``workdir``; a
    ``cache`` (:class:`RunCache`) that holds this very run reads it back instead.
    A run that stops with an error raises :class:`LammpsError`."""
    options = options or Options()
    os.makedirs(workdir, exist_ok=True)
    data_file = os.path.join(workdir, "scene.data")
    if options.gravity is None:
        lammps_data.write_data(data_file, scene)
    else:    # with the charge of grav/long's kspace solver (as in header)
        lammps_data.write_data(data_file, scene, f"SPH-DI scene {scene.meta.get('name', '')} with gravity",
                               atom_style="hybrid sph charge")
    script = input_script(scene, scheme, times, "scene.data", options)
    launch_options = dict(nprocs=nprocs, progress=options.progress, t_end=max(times) if times else None,
                          label=f"{scene.meta.get('name', 'scene')} {scheme}")
    process = run_script(script, workdir, cache=cache, **launch_options)
    wall = process.check(os.path.join(workdir, "in.run"))
    # a run cut to options.steps has the snapshots up to where it stopped
    try:
        return read_back(workdir, scheme, times, wall, strict=options.steps is None)
    except (OSError, RuntimeError, IndexError, ValueError):
        if not process.cached:
            raise
    # the cached run's dumps were removed since (validate keeps only those of its figures)
    cache.forget(workdir)
    return run(scene, scheme, times, workdir, nprocs, options, cache)


def read_back(workdir, scheme, times, wall, strict=True):
    """The Result of the run in ``workdir``: thermo from its log, the snapshot at
    t = 0 and the first one at or after each output time (``strict`` False: up
    to the last one written)."""
    with open(os.path.join(workdir, "log.lammps")) as fh:
        log_text = fh.read()
    thermo = parse_thermo(log_text)
    first = initial_dump(workdir)
    snapshots = [dict(lammps_data.read_dump(os.path.join(workdir, first))[0], file=first)]
    snapshots += snapshots_at(workdir, times, strict)
    steps = int(thermo["step"][-1]) if thermo else 0
    return Result(scheme, snapshots, thermo, wall, steps, workdir, log_warnings(log_text))


# the snapshot at t = 0: written by the run's time dump at its set-up, or (an input
# without output times) by write_dump
INITIAL_DUMP, INITIAL_TIME_DUMP = "dump.0.bin", "dump.t.0.bin"
# the time dumps: dump.t.<step>.bin
TIME_DUMPS = "dump.t.*.bin"


def initial_dump(workdir):
    """The name of the snapshot at t = 0 of the run in ``workdir``."""
    return INITIAL_DUMP if os.path.exists(os.path.join(workdir, INITIAL_DUMP)) else INITIAL_TIME_DUMP


def snapshots_at(workdir, times, strict=True):
    """The first snapshot of the time dumps (dump.t.<step>.bin) at or after each output
    time; each carries the name of its file under "file".  A missing time is an
    error, or (strict False) ends the list."""
    dumped = []
    for name in os.listdir(workdir):
        if name.startswith("dump.t."):
            for snap in lammps_data.read_dump(os.path.join(workdir, name)):
                dumped.append(dict(snap, file=name))
    dumped.sort(key=lambda snap: snap["time"])
    out = []
    for t in times:
        later = [snap for snap in dumped if snap["time"] >= t * (1 - 1e-9)]
        if not later and not strict:
            break
        if not later:
            raise RuntimeError(f"{workdir}: no snapshot at time {t} (the run stopped early?)")
        out.append(later[0])
    return out


def pressure(snapshot, scene):
    """P = (gamma_t - 1) rho u for every scheme, gamma_t that of the particle's
    type (pair disph stores the DISPH density rho = P / ((gamma-1) u) in
    atom->rho, so this is its smoothed pressure)."""
    from .analysis import snapshot as particles

    return particles(snapshot, scene).require("P").P
