"""fix disph/cosmo: a uniform gas in an expanding periodic box, z = 99 -> 0.

Astrophysical units (units lj read as Mpc, 1e10 Msun, km/s): H0 = 100 km/s/Mpc, G =
43.00917. 2 x 8^3 particles on a bcc lattice, DISPH with viscosity, PPPM gravity with
the mean density of Omega_m rho_crit. What a uniform box must do, to the accuracy
stated: stay where it is (no force on the lattice), keep its comoving energy (the
physical u falls as a^(-3(gamma-1)) exactly: no heating by the Hubble flow in the
viscosity), follow the closed-form a(t) of Einstein-de Sitter and flat Lambda-CDM;
a bulk peculiar flow decays as 1/a and drifts by the exact int dt/a^2; 1 and 2 MPI
ranks agree to round-off."""
import math

import numpy as np
import pytest

from cosmo_boxes import box_fixtures, run_box
from mpi_run import lmp_mpi, read_last_dump

L, N, H0, G = 10.0, 8, 100.0, 43.00917
GAMMA = 5.0 / 3.0
Z_BEGIN = 99.0
U_BEGIN = 1.0    # physical specific energy at z = 99, (km/s)^2 (about 100 K)


def script(omega_m=1.0, omega_lambda=0.0, gravity=True, vbulk=0.0, dlna=0.02, extra_fix="", end="z 0"):
    rho_crit = 3.0 * H0 ** 2 / (8.0 * math.pi * G)
    mass = omega_m * rho_crit * L ** 3 / (2 * N ** 3)
    a0 = 1.0 / (1.0 + Z_BEGIN)
    esph = mass * U_BEGIN * a0 ** (3 * (GAMMA - 1))    # comoving energy m u_c
    if gravity:
        forces = f"""
atom_style hybrid sph charge
{{box}}
pair_style hybrid/overlay disph viscosity 1.0 2.0 grav/long {G} 0.1 3.0
pair_coeff * * disph {GAMMA!r}
pair_coeff * * grav/long
pair_modify table 0
kspace_style pppm 1.0e-4
kspace_modify mesh 16 16 16
"""
    else:
        forces = f"""
atom_style sph
{{box}}
pair_style disph viscosity 1.0 2.0
pair_coeff * * {GAMMA!r}
"""
    box = f"""
atom_modify map array
boundary p p p
lattice bcc {2.0 / (L / N) ** 3!r} origin 0.25 0.25 0.25
region box block 0 {N} 0 {N} 0 {N}
create_box 1 box
create_atoms 1 box
mass 1 {mass!r}
set type 1 sph/e {esph!r}
velocity all set {vbulk!r} {0.5 * vbulk!r} 0.0 units box
"""
    return "units lj\n" + forces.format(box=box) + f"""
fix h all disph/h 50
fix cosmo all disph/cosmo H0 {H0} omega_m {omega_m} omega_lambda {omega_lambda} &
    begin z {Z_BEGIN} end {end} dlna {dlna} {extra_fix}
compute e all property/atom esph
compute esum all reduce sum c_e
fix series all print 5 "$(time:%.17g) $(f_cosmo[1]:%.17g) $(c_esum:%.17g)" file series.txt screen no
run 0 post no
write_dump all custom start.dump id x y z vx vy vz c_e modify format float %.17g
run 1000
write_dump all custom end.dump id x y z vx vy vz c_e modify format float %.17g
print "FINAL $(time:%.17g) $(f_cosmo[1]:%.17g) $(step)"
"""


def run(tmp_path_factory, name, nprocs, **kwargs):
    return run_box(tmp_path_factory, name, nprocs, script(**kwargs))


eds, eds_2ranks, lcdm = box_fixtures(script)


def a_eds(t):
    return (1.5 * H0 * t) ** (2.0 / 3.0)


def a_flat_lcdm(t, om=0.3, ol=0.7):
    return (om / ol) ** (1.0 / 3.0) * np.sinh(1.5 * math.sqrt(ol) * H0 * t) ** (2.0 / 3.0)


def test_run_ends_at_z0_in_steps_of_dlna(eds):
    # ln(100) / 0.02 = 230.3: 230 steps of 0.02 and the rest split into... one more
    assert eds["a"] == pytest.approx(1.0, rel=1e-12)
    assert eds["t"] == pytest.approx(2.0 / (3.0 * H0), rel=1e-12)
    assert eds["steps"] == math.ceil(math.log(100.0) / 0.02)
    assert "reached a = 1 (z = 0)" in eds["log"]


@pytest.mark.parametrize("end, steps", [("a 0.0102", 1), ("a 0.0125", 12)])
def test_the_step_on_the_end_prints_its_thermo_row(tmp_path, end, steps):
    """The step that ends on *end* is a thermo step (also when it is the first of the
    run), with the energy of compute pe tallied on it: the log's row of the run's last
    step is at a = end and holds the state a run 0 afterwards prints."""
    text = script(gravity=False, end=end).replace("run 1000", (
        "thermo_style custom step f_cosmo ke pe\nthermo_modify format float %.17g\nthermo 1000\n"
        "print RUN\nrun 1000\nrun 0 post no"))
    log = lmp_mpi(1, text, str(tmp_path))
    rows = [[float(w) for w in line.split()] for line in log[log.rindex("\nRUN\n"):].splitlines()
            if len(line.split()) == 4 and line.split()[0].isdigit()]
    # the set-up of the run (step 0), its last step, the run 0
    assert [r[0] for r in rows] == [0, steps, steps]
    last, again = rows[1], rows[2]
    assert last[1] == pytest.approx(float(end.split()[1]), rel=1e-12)
    assert last[1:3] == again[1:3]
    assert last[3] == pytest.approx(again[3], rel=1e-12)


@pytest.mark.parametrize("model", ["eds", "lcdm"])
def test_scale_factor_follows_closed_form(model, request):
    res = request.getfixturevalue(model)
    t, a = res["series"][:, 0], res["series"][:, 1]
    exact = a_eds(t) if model == "eds" else a_flat_lcdm(t)
    assert len(t) > 40 and a[0] == pytest.approx(0.01, rel=1e-14)
    np.testing.assert_allclose(a, exact, rtol=1e-8, atol=0)
    # dlna per step: a grows by exp(0.02) every step, 5 steps between lines
    np.testing.assert_allclose(np.diff(np.log(a))[:-2], 5 * 0.02, rtol=1e-10)


@pytest.mark.parametrize("model", ["eds", "lcdm"])
def test_uniform_box_stays_uniform_and_cools_adiabatically(model, request):
    res = request.getfixturevalue(model)
    start, end = res["start"], res["end"]
    dx = np.max(np.abs(np.stack([end[k] - start[k] for k in "xyz"])))
    assert dx < 1e-10 * L, f"the lattice moved by {dx}"
    # comoving energy unchanged: physical u = u_c a^(-3(gamma-1)) follows the adiabat
    a, esum = res["series"][:, 1], res["series"][:, 2]
    u_phys = esum / esum[0] * U_BEGIN * (a / a[0]) ** (-3 * (GAMMA - 1))
    np.testing.assert_allclose(u_phys, U_BEGIN * (a / a[0]) ** (-3 * (GAMMA - 1)), rtol=1e-8)
    np.testing.assert_allclose(end["c_e"], start["c_e"], rtol=1e-8)


def test_one_and_two_ranks_agree(eds, eds_2ranks):
    assert eds_2ranks["steps"] == eds["steps"]
    np.testing.assert_allclose(eds_2ranks["series"], eds["series"], rtol=1e-13)
    for k in "xyz":
        np.testing.assert_allclose(eds_2ranks["end"][k], eds["end"][k], rtol=0, atol=1e-12 * L)
    np.testing.assert_allclose(eds_2ranks["end"]["c_e"], eds["end"]["c_e"], rtol=1e-13)


@pytest.mark.parametrize("nprocs", [1, 2])
def test_bulk_flow_decays_as_one_over_a_and_drifts_exactly(tmp_path_factory, nprocs):
    """A uniform peculiar velocity v0 (no force): w = a v is conserved, so v = v0 a0/a,
    and the comoving displacement is w int dt/a^2 = v0 a0 (2/H0)(a0^-1/2 - a^-1/2) in
    Einstein-de Sitter (hydro only: the SPH forces of a translated lattice vanish)."""
    v0 = 1000.0
    res = run(tmp_path_factory, f"bulk{nprocs}", nprocs, gravity=False, vbulk=v0)
    a0, a1 = 0.01, res["a"]
    assert a1 == pytest.approx(1.0, rel=1e-12)
    shift = v0 * a0 * (2.0 / H0) * (a0 ** -0.5 - a1 ** -0.5)
    assert shift > 0.5 * L / N    # a real displacement, across lattice cells
    start, end = res["start"], res["end"]
    dx = np.mod(end["x"] - start["x"] + 0.5 * L, L) - 0.5 * L
    dy = np.mod(end["y"] - start["y"] + 0.5 * L, L) - 0.5 * L
    np.testing.assert_allclose(dx, np.mod(shift + 0.5 * L, L) - 0.5 * L, rtol=0, atol=1e-8 * shift)
    np.testing.assert_allclose(dy, 0.5 * shift, rtol=0, atol=1e-8 * shift)
    np.testing.assert_allclose(end["vx"], v0 * a0 / a1, rtol=1e-8)
    np.testing.assert_allclose(end["vy"], 0.5 * v0 * a0 / a1, rtol=1e-8)
    np.testing.assert_allclose(end["c_e"], start["c_e"], rtol=1e-8)


def sound_wave_script(cosmological, steps=400):
    """A standing sound wave along x in a 32 x 4 x 4 lattice of gamma = 5/3 gas, no
    viscosity: either in the expanding box, z = 99 -> 0, or (the reference) in a static
    box with fix sph over the drift time tau = int dt/a^2 of that expansion. The
    static velocity is w = a v: the peculiar velocity at a = 0.01 is 100 times it."""
    n, width = 32, 4
    spacing = L / n
    tau = (2.0 / H0) * (100.0 ** 0.5 - 1.0)
    c = 0.625 * L / tau    # omega tau = 5 pi / 4: v = cos(5 pi/4) A c sin(k x), sensitive to the phase
    amp = 0.01
    u = c * c / (GAMMA * (GAMMA - 1.0))
    integrate = (f"fix cosmo all disph/cosmo H0 {H0} begin z 99 end z 0 dlna 0.02" if cosmological
                 else f"fix i all sph\ntimestep {tau / steps!r}")
    return f"""
units lj
atom_style sph
atom_modify map array
boundary p p p
lattice sc {spacing ** -3!r} origin 0.5 0.5 0.5
region box block 0 {n} 0 {width} 0 {width}
create_box 1 box
create_atoms 1 box
mass 1 1.0
set type 1 sph/e {u!r}
variable vx atom {amp * c * (100.0 if cosmological else 1.0)!r}*sin(2*PI*x/{L!r})
velocity all set v_vx 0.0 0.0 units box
pair_style disph viscosity 0.0 0.0
pair_coeff * * {GAMMA!r}
fix h all disph/h 50
{integrate}
run {steps if not cosmological else 1000}
write_dump all custom end.dump id x vx modify format float %.17g
""", amp * c


def test_gamma_five_thirds_gas_is_the_static_gas_in_drift_time(tmp_path_factory):
    """For gamma = 5/3 without gravity and viscosity the comoving equations in w = a v
    are those of a static box in tau = int dt/a^2 (pressure force ~ a^-2 = the drift
    factor): a sound wave must reproduce the static run, which tests the hydro kick
    factor and the comoving energy equation."""
    ends = {}
    for cosmological in (True, False):
        text, vamp = sound_wave_script(cosmological)
        cwd = tmp_path_factory.mktemp("wave")
        lmp_mpi(1, text, str(cwd))
        ends[cosmological] = read_last_dump(cwd / "end.dump")
    static, cosmo = ends[False], ends[True]
    # the static wave is the linear one to the accuracy of SPH's sound speed on this
    # lattice (2 % slow: phase 3.85 instead of 5 pi/4, v = -0.76 instead of -0.71 vamp)
    shape = np.sin(2 * np.pi * static["x"] / L)
    projection = np.dot(static["vx"], shape) / np.dot(shape, shape)
    assert projection == pytest.approx(math.cos(1.25 * math.pi) * vamp, rel=0.1)
    # and the expanding run is the static one: a phase error of 0.01 shows as 0.7 % of vamp
    # (measured 0.42 % at dlna 0.02, mostly the first-order energy error of fix sph's run)
    np.testing.assert_allclose(cosmo["vx"], static["vx"], rtol=0, atol=0.01 * vamp)
    np.testing.assert_allclose(cosmo["x"], static["x"], rtol=0, atol=1e-3 * L / 32)


ERROR_BASE = """
units {units}
atom_style {style}
lattice sc {density}
region box block 0 4 0 4 0 4
create_box 1 box
create_atoms 1 box
mass 1 1.0
set type 1 sph/e 1.0
{pair}
fix h all disph/h 20
{fixes}
run 0 post no
"""
COSMO_OK = "fix c all disph/cosmo H0 100 begin z 99 end z 0"


def run_error_script(units="lj", style="sph", density=1.0, pair="pair_style disph\npair_coeff * * 1.6666667",
                     fixes=COSMO_OK):
    import sphdi
    lmp = sphdi.lammps()
    try:
        lmp.commands_string(ERROR_BASE.format(units=units, style=style, density=density, pair=pair,
                                              fixes=fixes))
    finally:
        lmp.close()


def test_good_error_script_runs():
    run_error_script()


GRAVITY = ("pair_style hybrid/overlay disph grav/long 43.00917 0.1 1.0\npair_coeff * * disph 1.6666667\n"
           "pair_coeff * * grav/long\npair_modify table 0\nkspace_style pppm 1.0e-4")


@pytest.mark.parametrize("changes,message", [
    (dict(fixes=COSMO_OK + " dlnaa 0.1"), r"unknown keyword 'dlnaa'"),
    (dict(fixes=COSMO_OK + " bins 3"), r"bins 3 is not available .* use fix disph/kdk for time bins"),
    (dict(fixes=COSMO_OK + " limiter 2"), r"unknown keyword .limiter."),
    (dict(fixes=COSMO_OK + " dlna 0"), r"dlna must be in \(0,1\], got 0"),
    (dict(fixes=COSMO_OK + " cfl 2"), r"cfl must be in \[0,1\] \(0: no CFL limit\), got 2"),
    (dict(fixes=COSMO_OK + " softmax 0.1"), r"softmax needs a gravity pair style"),
    (dict(fixes=COSMO_OK + " accel 0.1"), r"accel needs a gravity pair style"),
    (dict(fixes=COSMO_OK + " accel -1"), r"accel ETA must be > 0, got -1"),
    (dict(fixes=COSMO_OK + " omega_m"), r"keyword 'omega_m' needs 1 value"),
    (dict(fixes="fix c all disph/cosmo begin z 99 end z 0"), r"keyword H0 is required"),
    (dict(fixes="fix c all disph/cosmo H0 100 end z 0"), r"keyword begin \(a or z\) is required"),
    (dict(fixes="fix c all disph/cosmo H0 100 begin x 99 end z 0"),
     r"begin takes 'a VALUE' or 'z VALUE', got 'x'"),
    (dict(fixes="fix c all disph/cosmo H0 100 begin z 0 end z 99"),
     r"end scale factor 0\.01 must be larger than the begin 1"),
    (dict(fixes="fix c all disph/cosmo H0 -1 begin z 99 end z 0"), r"H0 must be > 0, got -1"),
    (dict(fixes="fix c all disph/cosmo H0 100 omega_m 3 begin z 99 end a 2"),
     r"omega_m = 3, omega_lambda = 0: H\(a\)\^2 <= 0 at a = 1\.5"),
    (dict(fixes="fix c all disph/cosmo H0 100 omega_m 0 omega_lambda 1 begin z 99 end z 0"),
     r"omega_m \+ omega_r = 0"),
    (dict(fixes=COSMO_OK + "\nfix i all sph"), r"sets the time step itself: remove fix sph"),
    (dict(fixes=COSMO_OK + "\nfix dt all disph/dt 0.3"), r"remove fix disph/dt"),
    (dict(units="real"), r"needs units lj, .*got units real"),
    (dict(style="hybrid sph charge", pair=GRAVITY),
     r"mean comoving density 1 is not omega_m 1 times the critical density .* = 27\.7536"),
])
def test_bad_input_names_the_problem(changes, message):
    with pytest.raises(Exception, match=message):
        run_error_script(**changes)


def test_consistent_density_with_gravity_runs():
    rho_crit = 3.0 * H0 ** 2 / (8.0 * math.pi * G)
    run_error_script(style="hybrid sph charge", pair=GRAVITY, density=rho_crit)


def test_restart_continues_the_expansion(tmp_path_factory):
    """Half the run, write_restart, a new LAMMPS from the restart file: the scale factor,
    the cosmic time and the bulk-flow drift continue as in one run."""
    v0 = 1000.0
    whole = run(tmp_path_factory, "whole", 1, gravity=False, vbulk=v0)
    cwd = tmp_path_factory.mktemp("restart")
    first = script(gravity=False, vbulk=v0).replace("run 1000", "run 100\nwrite_restart half.restart", 1)
    first = first[:first.index("write_restart half.restart") + len("write_restart half.restart")]
    lmp_mpi(1, first, str(cwd))
    second = f"""
read_restart half.restart
fix h all disph/h 50
fix cosmo all disph/cosmo H0 {H0} omega_m 1.0 omega_lambda 0.0 begin z {Z_BEGIN} end z 0 dlna 0.02
print "RESUMED $(time:%.17g) $(f_cosmo[1]:%.17g)"
run 1000
write_dump all custom end.dump id x y z vx vy vz modify format float %.17g
print "FINAL $(time:%.17g) $(f_cosmo[1]:%.17g) $(step)"
"""
    log = lmp_mpi(1, second, str(cwd))
    resumed = [l.split() for l in log.splitlines() if l.startswith("RESUMED")][0]
    a_resumed = 0.01 * math.exp(100 * 0.02)
    assert float(resumed[2]) == pytest.approx(a_resumed, rel=1e-12)
    assert float(resumed[1]) == pytest.approx(2.0 / (3.0 * H0) * a_resumed ** 1.5, rel=1e-12)
    final = [l.split() for l in log.splitlines() if l.startswith("FINAL")][0]
    assert int(final[3]) == whole["steps"]
    assert float(final[1]) == pytest.approx(whole["t"], rel=1e-14)
    end = read_last_dump(cwd / "end.dump")
    for k in ("x", "y", "vx", "vy"):
        np.testing.assert_allclose(end[k], whole["end"][k], rtol=1e-12, atol=1e-12 * L)


ZELDOVICH_LX, ZELDOVICH_NX = 64.0, 64    # Mpc/h (H0 = 100), particles along the wave


def zeldovich_script(formulation, cosmo_extra=""):
    """One plane wave along x in a 64 x 4 x 4 lattice (1 Mpc/h spacing), Einstein-de
    Sitter, cold gas, caustic at a_c = 0.5 (z = 1): Zel'dovich displacements and
    velocities at a = 0.01, then z = 3 and (a second run) z = 1.5."""
    k = 2 * math.pi / ZELDOVICH_LX
    a_i, a_c = 0.01, 0.5
    mass = 3.0 * H0 ** 2 / (8.0 * math.pi * G) * (ZELDOVICH_LX / ZELDOVICH_NX) ** 3
    word = "ssph " if formulation == "ssph" else ""
    return f"""
units lj
atom_style hybrid sph charge
atom_modify map array
boundary p p p
lattice sc 1.0 origin 0.5 0.5 0.5
region box block 0 {ZELDOVICH_NX} 0 4 0 4
create_box 1 box
create_atoms 1 box
mass 1 {mass!r}
set type 1 sph/e {1.0e-4 * mass!r}
write_dump all custom q.dump id x modify format float %.17g
variable vx atom {-H0 * math.sqrt(a_i) / a_c / k!r}*sin({k!r}*x)
variable dx atom {-(a_i / a_c) / k!r}*sin({k!r}*x)
velocity all set v_vx 0 0 units box
displace_atoms all move v_dx 0 0 units box
pair_style hybrid/overlay disph {word}viscosity 1.0 2.0 grav/long {G} 0.1 2.0
pair_coeff * * disph {GAMMA!r}
pair_coeff * * grav/long
pair_modify table 0
kspace_style pppm 1.0e-4
kspace_modify mesh 128 8 8
fix h all disph/h 50
compute state all disph/atom
fix cosmo all disph/cosmo H0 {H0} begin a {a_i} end z 3 dlna 0.02 {cosmo_extra}
run 10000
write_dump all custom z3.dump id x vx c_state[4] modify format float %.17g
unfix cosmo
fix cosmo all disph/cosmo H0 {H0} begin z 3 end z 1.5 dlna 0.02 {cosmo_extra}
run 10000
write_dump all custom z1.5.dump id x vx c_state[4] modify format float %.17g
"""


def zeldovich_errors(q, snap, a, a_c=0.5):
    """Position, density and velocity errors against the exact Zel'dovich solution
    x = q - D sin(kq)/k, rho = rho_bar / (1 - D cos(kq)), v = -H0 a^1/2 / a_c sin(kq)/k,
    with D = a / a_c (EdS growth)."""
    k = 2 * math.pi / ZELDOVICH_LX
    D = a / a_c
    x = q - D * np.sin(k * q) / k
    dx = np.mod(snap["x"] - x + 0.5 * ZELDOVICH_LX, ZELDOVICH_LX) - 0.5 * ZELDOVICH_LX
    rho = 3.0 * H0 ** 2 / (8.0 * math.pi * G) / (1.0 - D * np.cos(k * q))
    vamp = H0 * math.sqrt(a) / a_c / k
    v = -vamp * np.sin(k * q)
    drho = np.abs(snap["c_state[4]"] / rho - 1.0)
    return dict(dx=np.max(np.abs(dx)), rho_l1=np.mean(drho), rho_max=np.max(drho),
                v_l1=np.mean(np.abs(snap["vx"] - v)) / vamp, v_max=np.max(np.abs(snap["vx"] - v)) / vamp)


@pytest.mark.parametrize("formulation", ["disph", "ssph"])
def test_zeldovich_plane_wave_grows_as_linear_theory(tmp_path_factory, formulation):
    """Before shell crossing a plane wave is the exact Zel'dovich solution, growing with
    D = a: the gravity kick factor int dt/a, the drift int dt/a^2 and PPPM in the
    comoving box. At z = 3 (D = 0.5, density contrast 2) measured: positions 0.006
    spacings, density L1 0.44 % (DISPH) / 0.32 % (SSPH), max 0.84 % / 0.71 %, velocity L1 5e-4
    of its amplitude. At z = 1.5 (D = 0.8) the centre is physically converging and the
    viscosity heats it: the velocities stay within 1.5 %, the DISPH density of the cold
    particles next to the heated centre does not (see doc/cosmology.md)."""
    cwd = tmp_path_factory.mktemp(f"zeldovich_{formulation}")
    log = lmp_mpi(1, zeldovich_script(formulation), str(cwd))
    assert "reached a = 0.25 (z = 3)" in log and "reached a = 0.4 (z = 1.5)" in log
    q = read_last_dump(cwd / "q.dump")["x"]
    early = zeldovich_errors(q, read_last_dump(cwd / "z3.dump"), 0.25)
    assert early["dx"] < 0.02 * ZELDOVICH_LX / ZELDOVICH_NX
    assert early["rho_l1"] < 0.01 and early["rho_max"] < 0.02
    assert early["v_l1"] < 2e-3 and early["v_max"] < 5e-3
    late = zeldovich_errors(q, read_last_dump(cwd / "z1.5.dump"), 0.4)
    assert late["dx"] < 0.02 * ZELDOVICH_LX / ZELDOVICH_NX
    assert late["v_l1"] < 5e-3 and late["v_max"] < 0.015


def test_softening_is_comoving_up_to_the_physical_maximum(tmp_path, monkeypatch):
    """softmax: the comoving softening 0.1 is kept while its physical size 0.1 a is below
    softmax = 0.005 (a < 0.05), and is softmax / a after that."""
    import sphdi
    monkeypatch.chdir(tmp_path)
    lmp = sphdi.lammps()
    try:
        text = script(extra_fix="softmax 0.005", end="a 0.04")
        lmp.commands_string(text)
        assert lmp.extract_pair("softening")[1][1] == pytest.approx(0.1, rel=1e-15)
        lmp.commands_string("unfix cosmo\nfix cosmo all disph/cosmo H0 100 begin a 0.04 end a 0.2 softmax 0.005"
                            "\nrun 1000")
        assert lmp.extract_pair("softening")[1][1] == pytest.approx(0.005 / 0.2, rel=1e-14)
    finally:
        lmp.close()


def test_uniform_example_prints_its_expected_numbers(tmp_path):
    """examples/cosmology/uniform/in.uniform.eds as checked in: the last line of its
    README (a = 1 at t = 2/(3 H0) after 231 steps, no displacement, u on the adiabat)."""
    from pathlib import Path
    text = (Path(__file__).parents[2] / "examples" / "cosmology" / "uniform" / "in.uniform.eds").read_text()
    log = lmp_mpi(1, text, str(tmp_path))
    words = [l.split() for l in log.splitlines() if l.startswith("z=0:")][0]
    values = dict(zip(words[1::2], words[2::2]))
    assert int(values["step"]) == 231
    # the fix asks for a thermo line at the step that reaches the end
    assert any(l.split()[:1] == ["231"]
               for l in log.splitlines() if not l.startswith("z=0"))
    assert float(values["t"]) == pytest.approx(2.0 / (3.0 * H0), rel=1e-12)
    assert float(values["a"]) == pytest.approx(1.0, rel=1e-12)
    assert float(values["a_closed"]) == pytest.approx(1.0, rel=1e-12)
    assert float(values["max_displacement"]) < 1e-10 * L
    assert abs(float(values["u_phys/u_adiabat-1"])) < 1e-8


def test_acceleration_limit_in_physical_units(tmp_path):
    """accel ETA: dt_i = ETA sqrt(a eps_i / |g_i|) with the physical acceleration
    g = f / (m a^2). In the Zel'dovich wave |f|/m = 1.5 H0^2 a sin(kq)/(a_c k), so from z = 3
    to 1.5 the steps are Delta ln a = ETA sqrt(eps a_c k / (1.5 s)) a^-1/2 (s = the
    largest sin(kq) of the lattice), smaller than dlna: their number is
    2 (sqrt(0.4) - sqrt(0.25)) / (ETA sqrt(eps a_c k / (1.5 s)))."""
    eta, eps, a_c = 0.1, 0.1, 0.5
    k = 2 * math.pi / ZELDOVICH_LX
    s = np.max(np.sin(k * (np.arange(ZELDOVICH_NX) + 0.5) * ZELDOVICH_LX / ZELDOVICH_NX))
    expected = 2 * (math.sqrt(0.4) - math.sqrt(0.25)) / (eta * math.sqrt(eps * a_c * k / (1.5 * s)))
    log = lmp_mpi(1, zeldovich_script("disph", f"accel {eta}"), str(tmp_path))
    steps = [int(l.split()[-3].rstrip(":")) for l in log.splitlines() if l.startswith("Fix disph/cosmo: reached")]
    assert len(steps) == 2
    # + 1: the last step is split in two equal ones rather than leaving a sliver
    assert abs((steps[1] - steps[0]) - expected) <= 1.5, (steps, expected)
    q = read_last_dump(tmp_path / "q.dump")["x"]
    early = zeldovich_errors(q, read_last_dump(tmp_path / "z3.dump"), 0.25)
    assert early["rho_l1"] < 0.01 and early["v_l1"] < 2e-3
