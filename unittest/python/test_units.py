"""The same SPH run in every LAMMPS unit style gives the same physics.

A small 2-D Sod tube (pair disph, fix sph, fix disph/dt) is defined once in lj
units as a physical tube of length scale L0, mass scale M0 and time scale T0
(SI), and expressed in each other unit style through the SI values of that
style's distance, mass and time units (LAMMPS' units command) and LAMMPS' own
constant mvv2e, which fixes the style's energy unit (the kinetic energy in energy
units is mvv2e m v^2 / 2): E = M L^2 / (mvv2e T^2).
After converting back, positions, velocities, internal energies, the times and
time steps of fix disph/dt and the energy history agree with the lj run to
round-off (1e-10), with and without self-gravity (pair grav/cut, whose G is in
energy distance / mass^2 of the style); the CFL warning of fix disph/h reports
the same ratio in every style.
"""
import re

import numpy as np
import pytest

import sphdi
from sphdi import scenes

import sph_setup

AVOGADRO = 6.02214076e23
# SI value of each style's (distance, mass, time) unit
STYLE_UNITS = {
    "si": (1.0, 1.0, 1.0),
    "cgs": (1.0e-2, 1.0e-3, 1.0),
    "real": (1.0e-10, 1.0e-3 / AVOGADRO, 1.0e-15),
    "metal": (1.0e-10, 1.0e-3 / AVOGADRO, 1.0e-12),
    "electron": (5.29177210903e-11, 1.0e-3 / AVOGADRO, 1.0e-15),
    "micro": (1.0e-6, 1.0e-15, 1.0e-6),
    "nano": (1.0e-9, 1.0e-21, 1.0e-9),
}
# the lj tube as a physical one: 40 nm, air-like density and sound speed
L0, T0 = 40.0e-9, 1.2e-10
M0 = 1.2 * L0**3
ROUND_OFF = 1.0e-10
STEPS = 40
GAMMA = 1.4


def lammps_constant(style, name):
    lmp = sphdi.lammps()
    try:
        lmp.command(f"units {style}")
        return lmp.extract_global(name)
    finally:
        lmp.close()


def tolerance(style):
    """Round-off; in electron units LAMMPS' own constants have mvv2e ftm2v = 1 + 5.3e-9,
    so kinetic energy and acceleration disagree by that much (for any pair style):
    a few times that."""
    if style == "electron":
        return 5.0 * abs(lammps_constant(style, "mvv2e") * lammps_constant(style, "ftm2v") - 1.0)
    return ROUND_OFF


def scales(style):
    """Style units per lj unit: length, mass, time, energy."""
    if style == "lj":
        return dict(length=1.0, mass=1.0, time=1.0, energy=1.0)
    length, mass, time = STYLE_UNITS[style]
    energy = mass * length**2 / (lammps_constant(style, "mvv2e") * time**2)
    return dict(length=L0 / length, mass=M0 / mass, time=T0 / time,
                energy=(M0 * L0**2 / T0**2) / energy)


SCENE = scenes.sod(n_left=32, dimension=2, lattice_kind="hex", cross_section_cells=4)


def run_tube(style, tmp_path, gravity=False, fixed_dt=None, steps=STEPS, pair_extra=""):
    """The tube in unit style ``style`` (``pair_extra``: more pair disph keywords);
    returns the final state and the thermo rows, converted back to lj units."""
    s = scales(style)
    sc = SCENE
    lo = np.array([b[0] for b in sc.box])
    lengths = np.array([b[1] - b[0] for b in sc.box])
    x = (sc.x - lo) * s["length"]
    x[:, 2] = 0.0
    speed = s["length"] / s["time"]
    pair = f"disph disph viscosity 1.0 3.0 switch balsara {pair_extra}"
    coeffs = None
    if gravity:
        G = 0.5 * s["energy"] * s["length"] / s["mass"] ** 2
        pair = (f"hybrid/overlay disph viscosity 1.0 3.0 switch balsara grav/cut {G!r} "
                f"{0.05 * s['length']!r} {0.15 * s['length']!r}")
        coeffs = f"pair_coeff * * disph {GAMMA!r}\npair_coeff * * grav/cut"
    lmp = sph_setup.build(x, sc.v * speed, sc.mass * s["mass"], sc.mass * sc.u * s["energy"], 2,
                          lengths * s["length"], gamma=GAMMA, pair=pair, coeffs=coeffs,
                          rho_guess=sc.rho * s["mass"] / s["length"] ** 2, units=style,
                          thickness=s["length"])
    log = tmp_path / f"log.{style}"
    try:
        lmp.command(f"log {log}")
        if fixed_dt is None:
            lmp.command("fix dt all disph/dt 0.3")
            lmp.command(f"timestep {1e-3 * s['time']!r}")
        else:
            lmp.command(f"timestep {fixed_dt * s['time']!r}")
        lmp.commands_string("""
            thermo_style custom step time dt ke pe etotal
            thermo_modify norm no format float %.17g
            thermo 1
            """)
        lmp.command(f"run {steps}")
        st = sph_setup.state(lmp)
    finally:
        lmp.close()
    text = log.read_text()
    rows = np.array([[float(w) for w in line.split()] for line in text.splitlines()
                     if re.fullmatch(r"\s*\d+(\s+\S+){5}\s*", line)
                     and not line.split()[0].isalpha()])
    thermo = dict(time=rows[:, 1] / s["time"], dt=rows[:, 2] / s["time"],
                  ke=rows[:, 3] / s["energy"], pe=rows[:, 4] / s["energy"],
                  etotal=rows[:, 5] / s["energy"])
    mass = sc.mass
    return dict(x=st["x"] / s["length"], v=st["v"] / speed,
                u=st["esph"] / (mass * s["mass"]) / (s["energy"] / s["mass"]),
                thermo=thermo, log=text, box=lengths)


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    path = tmp_path_factory.mktemp("lj")
    return {False: run_tube("lj", path), True: run_tube("lj", path, gravity=True)}


def relative_differences(run, ref):
    """The largest differences of run against ref, each relative to its scale."""
    dx = run["x"] - ref["x"]
    dx -= ref["box"] * np.round(dx / ref["box"])     # across the periodic boundary
    c = np.sqrt(GAMMA * (GAMMA - 1.0) * ref["u"].max())
    e0 = abs(ref["thermo"]["etotal"][0])
    return {"x": np.abs(dx[:, :2]).max() / ref["box"][0],
            "v": np.abs(run["v"] - ref["v"]).max() / c,
            "u": np.abs(run["u"] / ref["u"] - 1.0).max(),
            "time": np.abs(run["thermo"]["time"] - ref["thermo"]["time"]).max() / ref["thermo"]["time"][-1],
            "dt": np.abs(run["thermo"]["dt"] / ref["thermo"]["dt"] - 1.0).max(),
            "etotal": np.abs(run["thermo"]["etotal"] - ref["thermo"]["etotal"]).max() / e0,
            "ke": np.abs(run["thermo"]["ke"] - ref["thermo"]["ke"]).max() / e0}


def energy_change(run):
    e = run["thermo"]["etotal"]
    return abs(e[-1] - e[0]) / abs(e[0])


def test_lj_reference_moves_and_conserves_energy(reference):
    """The reference runs are flows (the comparisons below could fail); the hydro run
    conserves energy to the time-integration error (with gravity the truncation of
    grav/cut at its cutoff changes the energy when pairs cross it, in every style alike)."""
    for gravity, ref in reference.items():
        assert ref["thermo"]["ke"][-1] > 1e-3 * ref["thermo"]["etotal"][0], gravity
    assert energy_change(reference[False]) < 1e-4
    d = relative_differences(reference[True], reference[False])
    assert d["v"] > 1e-6, "gravity must change the flow for its test to mean something"


@pytest.mark.parametrize("gravity", [False, True], ids=["hydro", "gravity"])
@pytest.mark.parametrize("style", list(STYLE_UNITS))
def test_same_tube_in_every_unit_style(reference, tmp_path, style, gravity):
    run = run_tube(style, tmp_path, gravity=gravity)
    d = relative_differences(run, reference[gravity])
    tol = tolerance(style)
    print(style, gravity, {k: f"{v:.2e}" for k, v in d.items()})
    assert max(d.values()) < tol, d
    assert energy_change(run) == pytest.approx(energy_change(reference[gravity]), abs=tol)


@pytest.fixture(scope="module")
def conduction_reference(tmp_path_factory):
    path = tmp_path_factory.mktemp("lj_conduction")
    return {signal: run_tube("lj", path, pair_extra=f"conduction 1 {signal}")
            for signal in ("price", "velocity")}


@pytest.mark.parametrize("signal", ["price", "velocity"])
@pytest.mark.parametrize("style", list(STYLE_UNITS))
def test_conduction_same_in_every_unit_style(reference, conduction_reference, tmp_path, style, signal):
    """The artificial conduction's signal speed (a speed from |dP|/rho, a specific
    energy) and its energy rate convert like the rest of the equations: the tube
    with conduction is the lj one in every style, and differs from the tube without."""
    ref = conduction_reference[signal]
    assert relative_differences(ref, reference[False])["u"] > 1e-4
    run = run_tube(style, tmp_path, pair_extra=f"conduction 1 {signal}")
    d = relative_differences(run, ref)
    assert max(d.values()) < tolerance(style), d


def courant_warning(log):
    m = re.search(r"WARNING: Fix disph/h: the time step (\S+) is (\S+) times the Courant limit "
                  r"(\S+) =", log)
    assert m, "no Courant warning"
    return float(m.group(1)), m.group(2), float(m.group(3))


@pytest.mark.parametrize("style", list(STYLE_UNITS))
def test_courant_warning_is_the_same_in_every_unit_style(tmp_path, style):
    """A fixed time step of 3x the lj Courant limit warns in every style with the
    same ratio, and the limit it names is the lj one in the style's time unit."""
    probe = run_tube("lj", tmp_path, fixed_dt=1.0, steps=0)
    _, _, limit_lj = courant_warning(probe["log"])
    ref = courant_warning(run_tube("lj", tmp_path, fixed_dt=3.0 * limit_lj, steps=0)["log"])
    dt, ratio, limit = courant_warning(run_tube(style, tmp_path, fixed_dt=3.0 * limit_lj, steps=0)["log"])
    t = scales(style)["time"]
    assert ratio == ref[1] == "3"
    assert limit / t == pytest.approx(ref[2], rel=1e-3)
    assert dt / t == pytest.approx(ref[0], rel=1e-12)
