"""The time-dependent viscosity switches of pair disph (switch mm97, switch cd10):
forces and energy rates with per-particle alpha_i against the brute-force reference,
exact conservation of the semi-discrete equations, the alpha update against a
brute-force numpy integration step by step, the rise at a shock, the decay in a
glass at rest and at a static contact, and the continuation of alpha across a
restart on 1 and 2 ranks."""
import numpy as np
import pytest

import reference_sph as ref
import sph_setup as S
from mpi_run import lmp_mpi, read_last_dump
from sphdi import scenes

GAMMA = 5 / 3
SWITCHES = {"mm97": "viscosity 1 3 switch mm97", "mm97 balsara": "viscosity 1 3 switch mm97 balsara yes",
            "cd10": "viscosity 1 3 switch cd10", "cd10 start": "viscosity 1 3 switch cd10 start 0.5"}


def random_gas(dim, seed=3):
    n = 6 if dim == 3 else 14
    x = S.perturbed_lattice(n, dim, jitter=0.3, seed=seed)
    rng = np.random.default_rng(seed)
    v = rng.normal(0, 0.3, (len(x), 3))
    if dim == 2:
        v[:, 2] = 0
    mass = np.full(len(x), 1.0 / len(x))
    esph = mass * rng.uniform(1, 2, len(x))
    return x, v, mass, esph


def alpha_of(lmp):
    """alpha_i sorted by atom ID (compute disph/atom, 1 rank)."""
    return S.state(lmp)["alpha"]


def sorted_atom(lmp, name):
    nlocal = lmp.extract_global("nlocal")
    order = np.argsort(lmp.numpy.extract_atom("id")[:nlocal])
    return np.array(lmp.numpy.extract_atom(name)[:nlocal])[order]


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("switch", list(SWITCHES))
def test_forces_with_alpha_i_match_reference_and_conserve(dim, switch):
    """After 8 steps alpha_i differ between particles: the forces of a fresh setup
    with them (esph changed, so the setup does not continue the run) are the
    reference's with alpha_ij = (alpha_i + alpha_j)/2, and the semi-discrete
    equations conserve momentum and energy to round-off."""
    x, v, mass, esph = random_gas(dim)
    lmp = S.build(x, v, mass, esph, dim, (1, 1, 1), pair=f"disph disph {SWITCHES[switch]}",
                  nngb=40 if dim == 3 else 20)
    lmp.command("timestep 0.01")
    lmp.command("run 8 post no")
    lmp.numpy.extract_atom("esph")[:lmp.extract_global("nlocal")] *= 1.01
    st = S.run0(lmp)
    alpha = alpha_of(lmp)
    lmp.close()
    assert alpha.std() > 1e-3 * alpha.mean()    # the alpha_i differ
    r = ref.evaluate(st["x"], st["v"], mass, st["esph"], np.full(len(mass), GAMMA), st["h"], dim,
                     (1, 1, 1), (True,) * 3, "disph", alpha=1.0, balsara="balsara" in switch, alpha_i=alpha)
    fe = np.abs(st["f"] - r["force"]).max() / np.abs(r["force"]).max()
    de = np.abs(st["desph"] - r["desph"]).max() / np.abs(r["desph"]).max()
    assert fe < 1e-12 and de < 1e-12, (fe, de)
    f, vv, de_dt = st["f"], st["v"], st["desph"]
    assert np.abs(f.sum(0)).max() <= 1e-12 * np.abs(f).sum()
    energy_rate = (vv * f).sum() + de_dt.sum()
    assert abs(energy_rate) <= 1e-12 * (np.abs(vv * f).sum() + np.abs(de_dt).sum())


@pytest.mark.parametrize("switch", ["mm97", "cd10"])
def test_alpha_update_matches_numpy(switch):
    """Step by step, alpha_i of the plugin is the brute-force integration (numpy,
    RK4 sub-steps) of the switch's equation with div v, curl v and v_sig of the
    reference at the positions, velocity estimates and h of the force evaluation
    (energy fixed: the sound speeds of the force evaluation are those of the end
    of the step, which the test reads)."""
    dim = 3
    x, v, mass, esph = random_gas(dim, seed=4)
    lmp = S.build(x, v, mass, esph, dim, (1, 1, 1), pair=f"disph disph {SWITCHES[switch]} energy fixed",
                  nngb=40)
    dt = 0.01
    lmp.command(f"timestep {dt}")
    lmp.command("dump probe all custom 1 /dev/null c_state[1]")
    gam = np.full(len(mass), GAMMA)

    def terms():
        st = S.state(lmp)
        r = ref.evaluate(st["x"], sorted_atom(lmp, "vest"), mass, st["esph"], gam, st["h"], dim,
                         (1, 1, 1), (True,) * 3, "disph", alpha=1.0)
        assert np.allclose(st["divv"], r["divv"], rtol=1e-10, atol=1e-10 * np.abs(r["divv"]).max())
        return r, st["h"]

    lmp.command("run 0 post no")
    alpha = alpha_of(lmp)
    assert np.all(alpha == (1.0 if switch == "mm97" else 2.0))    # the initial alpha_max
    before, _ = terms()
    changed = 0.0
    for _ in range(5):
        lmp.command("run 1 post no")
        r, h = terms()
        if switch == "mm97":
            expect = ref.mm97_step(alpha, r["divv"], r["c"], h, dt)
        else:
            expect = ref.cd10_step(alpha, r["divv"], r["curlv"], before["divv"], h, r["signal_velocity"], dt)
        new = alpha_of(lmp)
        assert np.allclose(new, expect, rtol=1e-9, atol=1e-12), np.abs(new - expect).max()
        changed = max(changed, np.abs(new - alpha).max())
        alpha, before = new, r
    lmp.close()
    assert changed > 1e-3    # the step moved alpha: the comparison is not trivial


def test_compute_reports_constant_alpha_without_time_dependent_switch():
    x, v, mass, esph = random_gas(2)
    lmp = S.build(x, v, mass, esph, 2, (1, 1, 1), pair="disph disph viscosity 0.7 3 switch balsara")
    S.run0(lmp)
    assert np.all(alpha_of(lmp) == 0.7)
    lmp.close()


def quiet_glass_scene(n=20):
    return scenes.uniform(n=n, dimension=2)


def build_scene(scene, pair):
    return S.build(scene.x, scene.v, scene.mass, scene.mass * scene.u, scene.dimension,
                   [hi - lo for lo, hi in scene.box][:2] + [1.0], types=scene.type, pair=pair,
                   gamma=scene.gamma)


def decay_constant(switch, c, h, vsig=None):
    """1/tau of the switch at rest: C c/h (mm97), l v_sig/(2h) (cd10; v_sig = 2c
    in a single gas at rest, max_j c_i + c_j at a contact)."""
    return 0.1 * c / h if switch == "mm97" else 0.05 * (2 * c if vsig is None else vsig) / (2 * h)


@pytest.mark.parametrize("switch", ["mm97", "cd10"])
def test_alpha_decays_in_a_glass_at_rest(switch):
    """A glass at rest is a quiet flow (residual motions of a few % of c): alpha_i
    falls from alpha_max to within 10% of (alpha_max - alpha_min) of alpha_min in 3
    decay times and within 1% in 6: the switch does not switch on."""
    scene = quiet_glass_scene()
    lmp = build_scene(scene, f"disph disph {SWITCHES[switch]}")
    lmp.command("dump probe all custom 1 /dev/null c_state[1]")
    lmp.command("run 0 post no")
    st = S.state(lmp)
    tau = 1.0 / decay_constant(switch, st["c"], st["h"]).min()
    dt = 0.2 * (st["h"] / st["c"]).min()
    lmp.command(f"timestep {float(dt)!r}")
    amin, amax = (0.1, 1.0) if switch == "mm97" else (0.0, 2.0)
    steps = int(np.ceil(3 * tau / dt))
    lmp.command(f"run {steps} post no")
    a3 = alpha_of(lmp)
    lmp.command(f"run {steps} post no")
    a6 = alpha_of(lmp)
    v = S.state(lmp)["v"]
    lmp.close()
    assert a3.max() < amin + 0.1 * (amax - amin)
    assert a6.max() < amin + 0.01 * (amax - amin)
    # the flow stayed quiet (the glass's residual motions, a few % of c)
    assert np.sqrt((v**2).sum(1)).max() < 0.05 * st["c"].min()


@pytest.mark.parametrize("start", [None, 0.5])
@pytest.mark.parametrize("switch", ["mm97", "cd10"])
def test_alpha_decays_at_a_static_contact(switch, start):
    """A 4:1 contact in pressure equilibrium (equal spacing, masses 4:1, on a
    lattice) at rest with DISPH: no pressure blip, no motion, and alpha_i decays
    exactly as at rest, alpha - alpha_min = (alpha_0 - alpha_min) exp(-t/tau_i),
    from alpha_0 = alpha_max or the sub-keyword start."""
    n = 16
    x = S.perturbed_lattice(n, 2)
    heavy = x[:, 0] < 0.5
    types = np.where(heavy, 1, 2)
    mass = np.where(heavy, 4.0, 1.0) / n**2
    esph = mass * np.where(heavy, 1.0, 4.0)    # P = (gamma-1) rho u equal on both sides
    words = SWITCHES[switch] + (f" start {start}" if start is not None else "")
    lmp = S.build(x, np.zeros_like(x), mass, esph, 2, (1, 1, 1), types=types, pair=f"disph disph {words}")
    lmp.command("dump probe all custom 1 /dev/null c_state[1]")
    lmp.command("run 0 post no")
    st = S.state(lmp)
    amin, amax = (0.1, 1.0) if switch == "mm97" else (0.0, 2.0)
    alpha0 = amax if start is None else start
    assert np.all(st["alpha"] == alpha0)
    assert np.abs(st["pressure"] / st["pressure"].mean() - 1).max() < 1e-12    # no blip
    dt = 0.2 * (st["h"] / st["c"]).min()
    steps = int(np.ceil(3 / decay_constant(switch, st["c"], st["h"]).min() / dt))    # 3 tau
    lmp.command(f"timestep {float(dt)!r}")
    lmp.command(f"run {steps} post no")
    alpha = alpha_of(lmp)
    after = S.state(lmp)
    lmp.close()
    assert np.abs(after["v"]).max() < 1e-10 * st["c"].min()
    expect = amin + (alpha0 - amin) * np.exp(-steps * dt * decay_constant(switch, st["c"], st["h"],
                                                                       st["signal_velocity"]))
    assert np.allclose(alpha, expect, rtol=1e-10)
    assert alpha.max() < amin + 0.1 * (amax - amin)    # 3 tau: near alpha_min


@pytest.mark.parametrize("switch", ["mm97", "cd10"])
def test_alpha_rises_at_a_shock(switch):
    """Two streams colliding at Mach ~2 in a glass whose alpha_i have decayed at
    rest: alpha_i rises towards alpha_max in the shocked gas (compressed by more
    than 1.5: its largest alpha_i above half-way, its median above 30 %) and stays
    low in the uniform streams the waves have not reached."""
    tile = quiet_glass_scene(24)
    x = np.concatenate([tile.x, tile.x + [1.0, 0.0, 0.0]])    # a 2 x 1 periodic glass
    mass = np.concatenate([tile.mass, tile.mass])
    esph = mass * np.concatenate([tile.u, tile.u])
    lmp = S.build(x, np.zeros_like(x), mass, esph, 2, (2, 1, 1), pair=f"disph disph {SWITCHES[switch]}",
                  gamma=tile.gamma)
    lmp.command("dump probe all custom 1 /dev/null c_state[1]")
    lmp.command("run 0 post no")
    st = S.state(lmp)
    c, h = st["c"].mean(), st["h"].mean()
    dt = 0.1 * h / c
    lmp.command(f"timestep {float(dt)!r}")
    lmp.command(f"run {int(5 / decay_constant(switch, c, h) / dt)} post no")
    amin, amax = (0.1, 1.0) if switch == "mm97" else (0.0, 2.0)
    assert alpha_of(lmp).max() < amin + 0.05 * (amax - amin)
    # vx = +2c for x < 1, -2c for x > 1: two shocks run out from x = 1, a
    # rarefaction from x = 0 (periodic)
    nlocal = lmp.extract_global("nlocal")
    xs = lmp.numpy.extract_atom("x")[:nlocal]
    vs = lmp.numpy.extract_atom("v")[:nlocal]
    vs[:, 0] = np.where(xs[:, 0] < 1.0, 2 * c, -2 * c)
    vs[:, 1] = 0.0
    lmp.command("timestep {!r}".format(float(0.5 * dt)))
    lmp.command(f"run {int(round(0.1 / (2 * c) / (0.5 * dt)))} post no")    # the streams move 0.1
    alpha = alpha_of(lmp)
    after = S.state(lmp)
    lmp.close()
    shocked = after["rho"] > 1.5 * st["rho"].mean()
    streams = np.abs(after["x"][:, 0] % 1.0 - 0.5) < 0.1    # 0.3 from either wave
    assert shocked.sum() > 20 and streams.sum() > 100
    assert alpha[shocked].max() > amin + 0.5 * (amax - amin)
    assert np.median(alpha[shocked]) > amin + 0.3 * (amax - amin)
    assert alpha[streams].max() < amin + 0.1 * (amax - amin)


def script(setup, steps, switch, tail=""):
    return S.restart_script(setup, f"pair_style disph disph {SWITCHES[switch]}", f"""run {steps}
write_dump all custom final.dump id x y z vx vy vz c_st modify sort id format float %.17g
{tail}
""", st_columns=" alpha")


@pytest.fixture(scope="module")
def data_dir(tmp_path_factory):
    return S.write_random_gas(tmp_path_factory.mktemp("switch"), 7, seed=6)


@pytest.mark.parametrize("nprocs", [1, 2])
@pytest.mark.parametrize("switch", ["mm97", "cd10", "mm97 balsara", "cd10 start"])
def test_restart_continues_alpha(data_dir, tmp_path, switch, nprocs):
    """2N steps in one run against N steps, write_restart, read_restart and N steps:
    alpha_i and the trajectory agree to round-off (1 and 2 ranks: test_parallel.py)."""
    for name in ("continuous", "restarted"):
        (tmp_path / name).mkdir()
        (tmp_path / name / "gas.data").write_bytes((data_dir / "gas.data").read_bytes())
    lmp_mpi(nprocs, script("read_data gas.data", 20, switch), str(tmp_path / "continuous"))
    lmp_mpi(nprocs, script("read_data gas.data", 10, switch, "write_restart half.restart"),
            str(tmp_path / "restarted"))
    lmp_mpi(nprocs, script("read_restart half.restart", 10, switch), str(tmp_path / "restarted"))
    a = read_last_dump(f"{tmp_path}/continuous/final.dump")
    b = read_last_dump(f"{tmp_path}/restarted/final.dump")
    amin, amax = (0.0, 2.0) if switch.startswith("cd10") else (0.1, 1.0)
    assert a["c_st"].min() >= amin and a["c_st"].max() <= amax and a["c_st"].std() > 1e-3
    for c in ("x", "y", "z", "vx", "vy", "vz", "c_st"):
        assert np.abs(a[c] - b[c]).max() <= 1e-13 * np.abs(a[c]).max(), c
