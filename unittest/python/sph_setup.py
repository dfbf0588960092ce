"""Build small SPH systems inside an in-process LAMMPS (1 rank) for the tests."""
import numpy as np

import sphdi

COLUMNS = ["h", "number_density", "pressure", "rho", "u", "dudt", "c", "divv", "curlv",
           "switch", "grad_h_factor", "neighbors", "signal_velocity", "alpha"]


def perturbed_lattice(n_per_side, dim, box=1.0, jitter=0.0, seed=1):
    """n^D points on a cubic (square) lattice of a periodic box, jittered."""
    rng = np.random.default_rng(seed)
    dx = box / n_per_side
    axes = [np.arange(n_per_side) * dx + 0.5 * dx] * dim
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, dim)
    grid = grid + jitter * dx * rng.uniform(-0.5, 0.5, grid.shape)
    x = np.zeros((len(grid), 3))
    x[:, :dim] = grid
    return x


def build(x, v, mass, esph, dim, box_lengths, periodic=(True, True, True), types=None,
          gamma=5 / 3, pair="disph disph", nngb=None, fix_h_extra="", hmax=None, newton="on",
          rho_guess=None, units="lj", coeffs=None, thickness=1.0, threads=1):
    """A ready-to-run LAMMPS instance with pair disph, fix disph/h and fix sph, in the
    unit style ``units``; ``coeffs`` replaces the line ``pair_coeff * * GAMMA``;
    ``thickness`` is the z extent of a 2-D box; ``threads``: OpenMP threads
    (package omp)."""
    n = len(mass)
    types = np.ones(n, dtype=int) if types is None else np.asarray(types)
    masses = {t: mass[types == t][0] for t in np.unique(types)}
    for t, m in masses.items():
        assert np.allclose(mass[types == t], m), "atom_style sph has per-type masses"
    nngb = nngb if nngb is not None else (50 if dim == 3 else 20)
    lmp = sphdi.lammps()
    bnd = " ".join("p" if p else "f" for p in periodic)
    lo = [0.0, 0.0, -0.5 * thickness if dim == 2 else 0.0]
    hi = [box_lengths[0], box_lengths[1], 0.5 * thickness if dim == 2 else box_lengths[2]]
    if not all(periodic):   # open boundaries: keep every particle well inside
        pad = 0.5 * max(box_lengths)
        for k in range(dim):
            if not periodic[k]:
                lo[k] -= pad
                hi[k] += pad
    lmp.commands_string(f"""
        package omp {int(threads)}
        units {units}
        dimension {dim}
        boundary {bnd}
        newton {newton}
        atom_style sph
        atom_modify map array sort 0 0
        region box block {lo[0]} {hi[0]} {lo[1]} {hi[1]} {lo[2]} {hi[2]}
        create_box {int(types.max())} box
        """)
    assert lmp.extract_setting("nthreads") == threads
    for t, m in masses.items():
        lmp.command(f"mass {t} {float(m)!r}")
    ids = np.arange(1, n + 1, dtype=np.int32)
    lmp.create_atoms(n, ids.tolist(), types.astype(np.int32).tolist(),
                     np.asarray(x, float).ravel().tolist(), np.asarray(v, float).ravel().tolist())
    order = lmp.numpy.extract_atom("id")[:n] - 1
    lmp.numpy.extract_atom("esph")[:n] = np.asarray(esph, float)[order]
    if rho_guess is not None:
        lmp.numpy.extract_atom("rho")[:n] = np.asarray(rho_guess, float)[order]
    extra = fix_h_extra + (f" hmax {float(hmax)!r}" if hmax else "")
    lmp.commands_string(f"""
        pair_style {pair}
        {coeffs or f"pair_coeff * * {float(gamma)!r}"}
        fix h all disph/h {nngb} {extra}
        fix integrate all sph
        compute state all disph/atom
        neighbor 0.0 bin
        neigh_modify every 1 delay 0 check yes
        timestep 1e-4
        thermo_modify norm no
        """)
    return lmp


def state(lmp):
    """Per-particle arrays sorted by atom ID (1 rank), from the last run."""
    nlocal = lmp.extract_global("nlocal")
    tag = lmp.numpy.extract_atom("id")[:nlocal]
    order = np.argsort(tag)
    out = {k: np.array(lmp.numpy.extract_atom(k)[:nlocal])[order]
           for k in ("x", "v", "f", "esph", "desph")}
    arr = np.array(lmp.numpy.extract_compute("state", 1, 2)[:nlocal])[order]
    for k, name in enumerate(COLUMNS):
        out[name] = arr[:, k]
    return out


def run0(lmp):
    """Forces at the initial state; the dump makes compute disph/atom evaluate."""
    lmp.command("dump probe all custom 1 /dev/null c_state[1]")
    lmp.command("run 0 post no")
    lmp.command("undump probe")
    return state(lmp)


def write_random_gas(directory, n_per_side, seed):
    """gas.data in ``directory``: a random 3-D gas in the unit box (a lattice of
    n_per_side^3 jittered by 0.4 of the spacing, normal random velocities of
    deviation 0.5, u uniform in [0.5, 2]) with its smoothing lengths; returns
    ``directory``."""
    rng = np.random.default_rng(seed)
    x = perturbed_lattice(n_per_side, 3, jitter=0.4, seed=seed)
    N = len(x)
    v = rng.normal(0, 0.5, (N, 3))
    mass = np.full(N, 1.0 / N)
    esph = mass * rng.uniform(0.5, 2.0, N)
    lmp = build(x, v, mass, esph, 3, (1, 1, 1), nngb=40)
    lmp.command(f"write_data {directory}/gas.data")
    lmp.close()
    return directory


RESTART_HEAD = """
units lj
atom_style sph
atom_modify map array
{setup}
{pair}
fix h all disph/h 40
fix integrate all sph
fix dt all disph/dt 0.3{dt_keywords}
compute st all disph/atom{st_columns}
neighbor 0.02 bin
neigh_modify every 1 delay 0 check yes
{timestep}
"""


def restart_script(setup, pair_style, body, dt_keywords="", st_columns=""):
    """The input of the restart tests on the gas of :func:`write_random_gas`:
    ``setup`` (read_data gas.data, or read_restart FILE: then the pair style and
    the time step come from the restart file), fix disph/h, sph, disph/dt (with
    ``dt_keywords``), compute disph/atom st (with ``st_columns``), then ``body``."""
    fresh = not setup.startswith("read_restart")
    return RESTART_HEAD.format(setup=setup, pair=f"{pair_style}\npair_coeff * * 1.6666666666666667" if fresh else "",
                               timestep="timestep 1e-3" if fresh else "", dt_keywords=dt_keywords,
                               st_columns=st_columns) + body


def cubic_gas_commands(units="lj", u=1.0):
    """LAMMPS commands of a 4 x 4 x 4 simple cubic gas of unit masses, esph = u."""
    return f"""
units {units}
atom_style sph
lattice sc 1.0
region box block 0 4 0 4 0 4
create_box 1 box
create_atoms 1 box
mass 1 1.0
set type 1 sph/e {u}
"""
