"""Self-gravity: pair grav/cut (direct sum) and pair grav/long with the
unmodified kspace solvers (Ewald/PPPM for periodic boxes, MSM for open ones),
against slow references in sphdi.gravity; momentum, 1 vs 2 MPI ranks, error
messages, restart, and the Evrard collapse with DISPH and SSPH at CI size."""
import numpy as np
import pytest

import sphdi
from mpi_run import lmp_mpi, ranks, read_last_dump
from sphdi import analysis, lammps_data, scenes
from sphdi import gravity as gv

HYBRID = "hybrid sph charge"


def make_system(x, types, masses, lo, hi, boundary, commands, style=HYBRID):
    """A LAMMPS instance with atoms at x (types 1..), then `commands`, not yet run."""
    lmp = sphdi.lammps()
    lmp.commands_string(f"""
        units lj
        atom_style {style}
        atom_modify map array
        boundary {boundary}
        region box block {lo[0]} {hi[0]} {lo[1]} {hi[1]} {lo[2]} {hi[2]}
        create_box {len(masses)} box
        """)
    for t, m in masses.items():
        lmp.command(f"mass {t} {float(m)!r}")
    n = len(x)
    lmp.create_atoms(n, list(range(1, n + 1)), [int(t) for t in types],
                     np.asarray(x, float).ravel().tolist())
    lmp.commands_string(commands)
    return lmp


def forces_by_id(lmp):
    n = lmp.extract_global("nlocal")
    ids = lmp.numpy.extract_atom("id")[:n]
    out = np.zeros((n, 3))
    out[ids - 1] = lmp.numpy.extract_atom("f")[:n]
    return out


def run0_forces(lmp):
    lmp.commands_string("thermo_style custom step pe ecoul elong\nthermo_modify norm no\n"
                        "run 0 post no")
    return forces_by_id(lmp), lmp.get_thermo("pe")


def rel_rms(f, ref):
    return np.sqrt(((f - ref) ** 2).sum(1).mean() / (ref**2).sum(1).mean())


# ---------------------------------------------------------------------------
# two particles
# ---------------------------------------------------------------------------

H = 0.5      # softening length: Newtonian for r >= H
G = 1.7


@pytest.mark.parametrize("r", [0.0137, 0.1, 0.249, 0.25, 0.31, 0.4999, 0.5, 0.5001, 0.8, 2.3])
def test_two_particles_direct(r):
    """grav/cut: F = G m1 m2 K(r) r (= G m1 m2 / r^2 beyond H), E = -G m1 m2 S(r), to 1e-10."""
    m1, m2 = 1.3, 0.6
    x = [[0.1, 0.2, 0.3], [0.1 + r * 0.6, 0.2 + r * 0.8, 0.3]]
    lmp = make_system(x, [1, 2], {1: m1, 2: m2}, (-5, -5, -5), (5, 5, 5), "f f f",
                      f"pair_style grav/cut {G} {H} 4.0\npair_coeff * *")
    f, e = run0_forces(lmp)
    lmp.close()
    unit = np.array([0.6, 0.8, 0.0])
    mag = G * m1 * m2 * gv.softened_K(np.array([r]), H)[0] * r
    if r >= H:
        assert mag == pytest.approx(G * m1 * m2 / r**2, rel=1e-14)
    assert np.allclose(f[0], mag * unit, rtol=1e-10, atol=1e-10 * mag)    # attraction
    assert np.allclose(f[1], -mag * unit, rtol=1e-10, atol=1e-10 * mag)
    assert e == pytest.approx(-G * m1 * m2 * gv.softened_S(np.array([r]), H)[0], rel=1e-10)


def test_two_particles_softened_form_is_the_documented_polynomial():
    """The Python reference S, K against the closed forms of doc/pair_grav_long.rst."""
    u = np.array([0.0, 0.1, 0.3, 0.5, 0.7, 0.99, 1.0, 1.5])
    S = gv.softened_S(u, 1.0)
    K = gv.softened_K(u, 1.0)
    lo = u < 0.5
    mid = (u >= 0.5) & (u < 1)
    S_doc = np.where(lo, 2.8 - 16 / 3 * u**2 + 9.6 * u**4 - 6.4 * u**5,
                     3.2 - 1 / (15 * np.maximum(u, 1e-9)) - 32 / 3 * u**2 + 16 * u**3
                     - 9.6 * u**4 + 32 / 15 * u**5)
    K_doc = np.where(lo, 32 / 3 - 38.4 * u**2 + 32 * u**3,
                     64 / 3 - 48 * u + 38.4 * u**2 - 32 / 3 * u**3
                     - 1 / (15 * np.maximum(u, 1e-9) ** 3))
    assert np.allclose(S[lo | mid], S_doc[lo | mid], rtol=1e-14)
    assert np.allclose(K[lo | mid], K_doc[lo | mid], rtol=1e-14)
    assert np.allclose(S[u >= 1], 1 / u[u >= 1]) and np.allclose(K[u >= 1], 1 / u[u >= 1] ** 3)


def test_per_type_softening_mixes_geometrically():
    r = 0.3
    x = [[0, 0, 0], [r, 0, 0]]
    lmp = make_system(x, [1, 2], {1: 1.0, 2: 2.0}, (-5, -5, -5), (5, 5, 5), "f f f",
                      "pair_style grav/cut 1.0 0.1 4.0\npair_coeff 1 1 0.4\npair_coeff 2 2 0.9")
    f, e = run0_forces(lmp)
    lmp.close()
    h12 = np.sqrt(0.4 * 0.9)
    assert f[0, 0] == pytest.approx(2.0 * gv.softened_K(np.array([r]), h12)[0] * r, rel=1e-12)


def test_pair_write_tabulates_the_softened_force(tmp_path):
    """single() (pair_write, compute pair/local) with the masses of the type pair."""
    lmp = make_system(TWO, [1, 1], {1: 1.0, 2: 3.0}, (-5, -5, -5), (5, 5, 5), "f f f",
                      f"pair_style grav/cut 2.0 0.5 4.0\npair_coeff * *\n"
                      f"pair_write 1 2 7 r 0.1 1.3 {tmp_path}/grav.table GRAV")
    lmp.close()
    rows = np.array([[float(w) for w in line.split()] for line in open(tmp_path / "grav.table")
                     if len(line.split()) == 4 and line.split()[0].isdigit()])
    r = rows[:, 1]
    assert np.allclose(rows[:, 2], -6.0 * gv.softened_S(r, 0.5), rtol=1e-12)
    assert np.allclose(rows[:, 3], -6.0 * gv.softened_K(r, 0.5) * r, rtol=1e-12)


def test_two_particles_msm_open_boundaries():
    """grav/long + MSM in an open box: the exact softened Newtonian force to the MSM accuracy."""
    m1, m2 = 1.0, 2.0
    for r in [0.2, 0.45, 1.0, 1.7]:
        x = [[0, 0, 0], [r, 0, 0]]
        lmp = make_system(x, [1, 2], {1: m1, 2: m2}, (-4, -4, -4), (4, 4, 4), "f f f",
                          f"pair_style grav/long {G} {H} 2.0\npair_coeff * *\n"
                          "kspace_style msm 1e-7")
        f, e = run0_forces(lmp)
        lmp.close()
        exact = G * m1 * m2 * gv.softened_K(np.array([r]), H)[0] * r
        assert abs(f[0, 0] - exact) < 1e-5 * exact, (r, f[0, 0], exact)
        assert abs(f[1, 0] + exact) < 1e-5 * exact
        assert e == pytest.approx(-G * m1 * m2 * gv.softened_S(np.array([r]), H)[0], rel=1e-5)


def test_two_particles_pppm_equals_ewald_reference():
    """Periodic box: pair+PPPM (and pair+Ewald) against the Ewald reference, which has
    the periodic images and the k = 0 background."""
    L = 4.0
    x = np.array([[1.0, 1.0, 1.0], [1.35, 1.2, 1.1]])
    m = np.array([1.0, 2.0])
    fref, eref = gv.ewald_gravity(x, m, [L] * 3, G, H)
    for kspace, tol in [("ewald 1e-10", 1e-8), ("pppm 1e-7", 1e-5)]:
        lmp = make_system(x, [1, 2], {1: 1.0, 2: 2.0}, (0, 0, 0), (L, L, L), "p p p",
                          f"pair_style grav/long {G} {H} 1.8\npair_coeff * *\nkspace_style {kspace}")
        f, e = run0_forces(lmp)
        lmp.close()
        assert np.abs(f - fref).max() < tol * np.abs(fref).max(), (kspace, f, fref)
        assert e == pytest.approx(eref, rel=tol)


# ---------------------------------------------------------------------------
# many particles: PPPM vs Ewald, MSM vs direct
# ---------------------------------------------------------------------------

RANDOM_BOX = np.array([6.0, 6.0, 6.0])
TYPE_MASS = {1: 1.0, 2: 0.5, 3: 2.0}
TYPE_SOFT = {1: 0.4, 2: 0.6, 3: 0.3}


def random_box(n=64, seed=3):
    rng = np.random.default_rng(seed)
    types = rng.integers(1, 4, n)
    return rng.uniform(0, 1, (n, 3)) * RANDOM_BOX, types


def grav_long_commands(kspace, cut=2.0):
    return (f"pair_style grav/long {G} 0.5 {cut}\n"
            + "".join(f"pair_coeff {t} {t} {h}\n" for t, h in TYPE_SOFT.items())
            + f"kspace_style {kspace}\n")


@pytest.fixture(scope="module")
def periodic_reference():
    x, types = random_box()
    m = np.array([TYPE_MASS[t] for t in types])
    f, e = gv.ewald_gravity(x, m, RANDOM_BOX, G, gv.pair_softening(types, TYPE_SOFT))
    return x, types, f, e


@pytest.mark.parametrize("kspace,max_rms", [("ewald 1e-8", 1e-7), ("pppm 1e-5", 1e-4),
                                            ("pppm 1e-6", 1e-5)])
def test_random_periodic_box_against_ewald(periodic_reference, kspace, max_rms):
    x, types, fref, eref = periodic_reference
    lmp = make_system(x, types, TYPE_MASS, (0, 0, 0), RANDOM_BOX, "p p p",
                      grav_long_commands(kspace))
    f, e = run0_forces(lmp)
    lmp.close()
    assert rel_rms(f, fref) < max_rms
    assert e == pytest.approx(eref, rel=max_rms)
    # momentum: the net force vanishes to the solver accuracy
    frms = np.sqrt((fref**2).sum(1).mean())
    assert np.abs(f.sum(0)).max() < max_rms * frms * np.sqrt(len(f))


def cluster(n=200, seed=5):
    rng = np.random.default_rng(seed)
    return rng.normal(0, 1.0, (n, 3)), rng.integers(1, 4, n)


def test_isolated_cluster_msm_against_direct_sum():
    x, types = cluster()
    m = np.array([TYPE_MASS[t] for t in types])
    fref, eref = gv.direct_gravity(x, m, G, gv.pair_softening(types, TYPE_SOFT))
    lmp = make_system(x, types, TYPE_MASS, (-8, -8, -8), (8, 8, 8), "f f f",
                      grav_long_commands("msm 1e-5", cut=1.0))
    f, e = run0_forces(lmp)
    lmp.close()
    assert rel_rms(f, fref) < 1e-5
    assert e == pytest.approx(eref, rel=1e-5)
    frms = np.sqrt((fref**2).sum(1).mean())
    assert np.abs(f.sum(0)).max() < 1e-5 * frms * np.sqrt(len(f))
    # grav/cut with a cutoff beyond the cluster is the same direct sum, exactly
    lmp = make_system(x, types, TYPE_MASS, (-8, -8, -8), (8, 8, 8), "f f f",
                      f"pair_style grav/cut {G} 0.5 30.0\n"
                      + "".join(f"pair_coeff {t} {t} {h}\n" for t, h in TYPE_SOFT.items())
                      + "neigh_modify one 1000")
    f, e = run0_forces(lmp)
    lmp.close()
    assert rel_rms(f, fref) < 1e-12
    assert e == pytest.approx(eref, rel=1e-12)
    assert np.abs(f.sum(0)).max() < 1e-12 * frms * len(f)


def test_energy_tallies_per_atom_sum_to_total(periodic_reference):
    """compute pe/atom (pair + kspace) sums to thermo pe: per-atom tallies are right."""
    x, types, _, eref = periodic_reference
    lmp = make_system(x, types, TYPE_MASS, (0, 0, 0), RANDOM_BOX, "p p p",
                      grav_long_commands("pppm 1e-6")
                      + "compute pea all pe/atom\ncompute pesum all reduce sum c_pea\n"
                        "thermo_style custom step pe c_pesum\nthermo_modify norm no\nrun 0 post no")
    pe, pesum = lmp.get_thermo("pe"), lmp.extract_compute("pesum", 0, 0)
    lmp.close()
    assert pesum == pytest.approx(pe, rel=1e-10)
    assert pe == pytest.approx(eref, rel=1e-5)


# ---------------------------------------------------------------------------
# 1 vs 2 MPI ranks, restart
# ---------------------------------------------------------------------------


def _write_data(path, x, types, lo, hi):
    mass = np.array([TYPE_MASS[int(t)] for t in types])
    scene = scenes.Scene(x, np.zeros_like(x), mass, 1.0 / mass, np.ones(len(x)), types, tuple(zip(lo, hi)), 3,
                         (False,) * 3, gv.GAMMA)
    lammps_data.write_data(path, scene, atom_style="hybrid sph charge")


def _mpi_script(boundary, kspace, cut, steps, newton="on"):
    return f"""
units lj
newton {newton}
atom_style {HYBRID}
atom_modify map array
boundary {boundary}
read_data grav.data
{grav_long_commands(kspace, cut)}
neighbor 0.3 bin
fix nve all nve
timestep 0.002
thermo_style custom step pe ke etotal
thermo_modify norm no format float %.15g
run {steps}
write_dump all custom final.dump id x y z fx fy fz modify sort id format float %.17g
"""


@pytest.mark.parametrize("case", ["pppm", "msm"])
def test_one_and_two_ranks_and_newton_agree(tmp_path, case):
    if case == "pppm":
        x, types = random_box()
        _write_data(tmp_path / "grav.data", x, types, (0, 0, 0), RANDOM_BOX)
        script = _mpi_script("p p p", "pppm 1e-5", 2.0, 10)
    else:
        x, types = cluster(150)
        _write_data(tmp_path / "grav.data", x, types, (-8, -8, -8), (8, 8, 8))
        script = _mpi_script("f f f", "msm 1e-5", 1.0, 10)
    out = {}
    for n, newton in [(1, "on"), (2, "on"), (2, "off")]:
        text = script.replace("newton on", f"newton {newton}")
        log = lmp_mpi(n, text, str(tmp_path))
        assert ranks(log) == n
        out[n, newton] = read_last_dump(tmp_path / "final.dump")
    ref = out[1, "on"]
    fscale = np.abs(ref["fx"]).max()
    for key in [(2, "on"), (2, "off")]:
        for c in ("x", "y", "z"):
            assert np.abs(ref[c] - out[key][c]).max() < 1e-10, key
        for c in ("fx", "fy", "fz"):
            assert np.abs(ref[c] - out[key][c]).max() < 1e-8 * fscale, key


def test_restart_keeps_settings(tmp_path):
    x, types = random_box(32)
    lmp = make_system(x, types, TYPE_MASS, (0, 0, 0), RANDOM_BOX, "p p p",
                      grav_long_commands("pppm 1e-6"))
    f0, e0 = run0_forces(lmp)
    lmp.command(f"write_restart {tmp_path}/grav.restart")
    lmp.close()
    lmp = sphdi.lammps()
    lmp.commands_string(f"read_restart {tmp_path}/grav.restart\nkspace_style pppm 1e-6")
    f1, e1 = run0_forces(lmp)
    lmp.close()
    assert np.abs(f1 - f0).max() < 1e-12 * np.abs(f0).max()
    assert e1 == pytest.approx(e0, rel=1e-12)


# ---------------------------------------------------------------------------
# wrong combinations stop with a clear message
# ---------------------------------------------------------------------------

TWO = [[0, 0, 0], [1.0, 0.3, 0.0]]


@pytest.mark.parametrize("style,boundary,commands,message", [
    (HYBRID, "f f f", "pair_style grav/long 1.0 0.5 2.0\npair_coeff * *\nrun 0",
     r"requires a kspace style"),
    ("sph", "f f f", "pair_style grav/long 1.0 0.5 2.0\npair_coeff * *\nrun 0",
     r"requires atom attribute q"),
    (HYBRID, "f f f", "set atom 2 charge 0.5\npair_style grav/long 1.0 0.5 2.0\n"
     "pair_coeff * *\nkspace_style msm 1e-5\nrun 0", r"atom 2 has charge 0\.5 but gravity needs"),
    (HYBRID, "p p p", "pair_style hybrid/overlay grav/long 1.0 0.5 2.0 coul/long 2.0\n"
     "pair_coeff * * grav/long\npair_coeff * * coul/long\nkspace_style pppm 1e-5\nrun 0",
     r"cannot be combined with pair style coul/long"),
    (HYBRID, "p p p", "pair_style grav/long 1.0 0.5 2.0\npair_coeff * *\n"
     "kspace_style msm 1e-5\nrun 0", r"msm needs open boundaries"),
    (HYBRID, "p p p", "dielectric -1\npair_style grav/long 1.0 0.5 2.0\npair_coeff * *\n"
     "kspace_style pppm 1e-5\nrun 0", r"positive dielectric constant, got -1"),
    (HYBRID, "p p p", "pair_style grav/long 1.0 0.5 2.0\npair_coeff * *\n"
     "kspace_style pppm 1e-5\nvariable s equal 1.0\nfix a all adapt 1 kspace v_s\nrun 0",
     r"'scale' of kspace style pppm was changed to 1"),
    (HYBRID, "p p p", "pair_style grav/long 0 0.5 2.0", r"G must be > 0, got 0"),
    (HYBRID, "p p p", "pair_style grav/cut 1 -0.1 2.0", r"SOFTENING must be >= 0, got -0\.1"),
    (HYBRID, "p p p", "pair_style grav/cut 1 3 2.0", r"SOFTENING 3 is larger than CUTOFF 2\.0"),
    (HYBRID, "p p p", "pair_style grav/cut 1 0.5", r"expected 'pair_style grav/cut G SOFTENING"),
    (HYBRID, "p p p", "pair_style grav/long 1 0.5 2.0\npair_coeff * * 3.0\n"
     "kspace_style pppm 1e-5\nrun 0", r"softening 3 of type pair 1 1 is larger than the"),
    (HYBRID, "p p p", "pair_style grav/long 1 0.5 2.0\npair_coeff * * 0.3 2.0",
     r"expected 'pair_coeff I J \[SOFTENING\]', got 4 args"),
    (HYBRID, "p p p", "pair_style grav/cut 1 0.5 2.0\npair_coeff * * 0.3 0.2",
     r"SOFTENING 0\.3 is larger than the cutoff 0\.2"),
])
def test_wrong_input_is_a_clear_error(style, boundary, commands, message):
    with pytest.raises(Exception, match=message):
        lmp = make_system(TWO, [1, 1], {1: 2.0}, (-5, -5, -5), (5, 5, 5), boundary, "",
                          style=style)
        try:
            lmp.commands_string(commands)
        finally:
            lmp.close()


def test_changing_G_between_runs_updates_the_charges():
    lmp = make_system(TWO, [1, 1], {1: 2.0}, (-5, -5, -5), (5, 5, 5), "f f f",
                      "pair_style grav/long 1.0 0.5 2.0\npair_coeff * *\nkspace_style msm 1e-6")
    f1, _ = run0_forces(lmp)
    lmp.commands_string("pair_style grav/long 2.0 0.5 2.0\npair_coeff * *")
    f2, _ = run0_forces(lmp)
    q = np.array(lmp.numpy.extract_atom("q")[:2])
    lmp.close()
    assert np.allclose(f2, 2 * f1, rtol=1e-5)
    assert np.allclose(q, 2.0 * np.sqrt(2.0), rtol=1e-14)


# ---------------------------------------------------------------------------
# Evrard collapse with DISPH and SSPH
# ---------------------------------------------------------------------------

EVRARD_N = 1000          # about: the lattice gives 1173 particles
EVRARD_T = 2.0           # past maximum compression (t ~ 1.2) and the bounce
EVRARD_SOFT = 0.1


def disph_works_in_hybrid():
    """pair hybrid takes the word 'disph' for a new sub-style, so DISPH inside
    hybrid/overlay needs pair disph to accept the formulation by default."""
    lmp = sphdi.lammps()
    try:
        lmp.commands_string(f"""
            units lj
            atom_style {HYBRID}
            region box block 0 1 0 1 0 1
            create_box 1 box
            pair_style hybrid/overlay {gv.disph_substyle('disph', 'viscosity 1 2')} grav/cut 1 0.1 1
            """)
        return True
    except Exception:
        return False
    finally:
        lmp.close()


@pytest.mark.parametrize("scheme", ["ssph", "disph"])
def test_evrard_collapse_conserves_energy(tmp_path, scheme):
    if scheme == "disph" and not disph_works_in_hybrid():
        pytest.skip("pair disph cannot be given formulation disph inside pair_style hybrid "
                    "('disph' is a pair style name): pair disph must default to disph")
    th = gv.run_evrard(str(tmp_path / scheme), n=EVRARD_N, scheme=scheme, gravity="direct",
                       softening=EVRARD_SOFT, t_end=EVRARD_T, thermo_dt=0.1)
    assert th["time"][-1] >= EVRARD_T - 0.05
    # thermo etotal is kinetic + thermal (pair disph) + gravitational (grav/cut)
    assert np.allclose(th["etotal"], th["ke"] + th["ethermal"] + th["egrav"], rtol=1e-9, atol=1e-10)
    e0 = th["etotal"][0]
    assert e0 == pytest.approx(0.05 - 2 / 3, abs=0.03)        # softened, discrete sphere
    assert analysis.energy_error(th) < 0.02
    # the collapse happened: thermal energy grew many times, maximum compression near t ~ 1.2
    assert th["ethermal"].max() > 15 * th["ethermal"][0]
    assert 0.9 < gv.max_compression_time(th) < 1.5


def test_evrard_initial_potential_matches_direct_sum():
    """The potential energy LAMMPS tallies (pair grav/cut) is the reference N^2 sum."""
    sc = scenes.evrard(300)
    x, m = sc.x, sc.mass
    _, eref = gv.direct_gravity(x, m, 1.0, 0.1)
    lmp = make_system(x, np.ones(sc.n, int), {1: m[0]}, (-4, -4, -4), (4, 4, 4), "f f f",
                      "pair_style grav/cut 1.0 0.1 10\npair_coeff * *\nneigh_modify one 2000")
    _, e = run0_forces(lmp)
    lmp.close()
    assert e == pytest.approx(eref, rel=1e-12)
    assert e == pytest.approx(-2 / 3, rel=0.05)


def test_evrard_msm_follows_direct_sum(tmp_path):
    """The same early collapse with grav/long + MSM and with grav/cut agree, and both
    conserve energy: pair + kspace works inside the SPH time integration."""
    kw = dict(n=500, scheme="ssph", softening=0.12, t_end=0.5, thermo_dt=0.25)
    direct = gv.run_evrard(str(tmp_path / "direct"), gravity="direct", **kw)
    msm = gv.run_evrard(str(tmp_path / "msm"), gravity="msm", cutoff=0.6,
                        msm_modify="mesh 32 32 32 order 6", box_half=2.0, **kw)
    assert analysis.energy_error(msm) < 2e-3
    assert np.allclose(msm["egrav"], direct["egrav"], rtol=2e-3)
    assert np.allclose(msm["ke"], direct["ke"], rtol=2e-2, atol=1e-3)
