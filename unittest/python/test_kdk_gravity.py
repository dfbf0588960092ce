"""fix disph/kdk with self-gravity (pair grav/cut): a cold uniform ball, whose
acceleration limits spread the particles over several time bins."""
import numpy as np
import pytest

from mpi_run import lmp_mpi, ranks, read_last_dump
from test_kdk import read_steps

N_BALL = 300


@pytest.fixture(scope="module")
def ball(tmp_path_factory):
    """N_BALL particles of mass 1/N_BALL at rest, uniform in the unit sphere: the
    acceleration G M r / R^3 grows outward, so accel gives the outer particles the
    small steps and the inner ones dtmax."""
    directory = tmp_path_factory.mktemp("kdk_ball")
    rng = np.random.default_rng(11)
    x = rng.uniform(-1.0, 1.0, (4 * N_BALL, 3))
    x = x[np.linalg.norm(x, axis=1) < 1.0][:N_BALL]
    lines = ["cold ball", "", f"{N_BALL} atoms", "1 atom types", "",
             "-4 4 xlo xhi", "-4 4 ylo yhi", "-4 4 zlo zhi", "", "Masses", "",
             f"1 {1.0 / N_BALL!r}", "", "Atoms # atomic", ""]
    atoms = [f"{k + 1} 1 {p[0]:.17g} {p[1]:.17g} {p[2]:.17g}" for k, p in enumerate(x)]
    (directory / "ball.data").write_text("\n".join(lines + atoms) + "\n")
    # with charges (zero: grav/long sets them from the masses)
    atoms = [f"{k + 1} 1 0 {p[0]:.17g} {p[1]:.17g} {p[2]:.17g}" for k, p in enumerate(x)]
    lines[-2] = "Atoms # charge"
    (directory / "ball_q.data").write_text("\n".join(lines + atoms) + "\n")
    return directory


# the direct sum, and the real-space part of grav/long with a coarse MSM for the rest
GRAVITY = {
    "cut": ("atomic", "ball.data", "pair_style grav/cut 1.0 0.1 100\npair_coeff * *"),
    "msm": ("charge", "ball_q.data", "pair_style grav/long 1.0 0.1 0.6\npair_coeff * *\n"
            "kspace_style msm 1e-3\nkspace_modify cutoff/adjust no mesh 8 8 8 order 4"),
}


STORED = (53, 54, 55)    # the steps of the forces fix store/state keeps (below)


def script(integrate, steps, newton="on", timestep=1e-3, every=1, store=False, gravity="cut"):
    """The ball with grav/cut; a dump every ``every`` steps. With ``store`` the
    forces of the steps STORED (fix store/state, which tallies no energy) are
    written after the run."""
    kdk = integrate.startswith("disph/kdk")
    style, data, pair = GRAVITY[gravity]
    counters = " f_integrate[1] f_integrate[2]" if kdk else ""
    state = " f_integrate[1] f_integrate[4]" if kdk else ""
    stored, keep = "", ""
    for s in STORED if store else ():
        keep += f"fix s{s} all store/state {s} fx fy fz\n"
        stored += f" f_s{s}[1] f_s{s}[2] f_s{s}[3]"
    final = (f"write_dump all custom final.dump id x y z{stored} modify sort id format float %.17g"
             if store else "")
    return f"""
units lj
newton {newton}
atom_style {style}
atom_modify map array
boundary f f f
read_data {data}
{pair}
neighbor 0.1 {"nsq" if gravity == "cut" else "bin"}
neigh_modify every 1 delay 0 check yes one 1000
fix integrate all {integrate}
{keep}timestep {timestep}
thermo_style custom step time pe ke etotal{counters}
thermo_modify norm no format float %.17g
dump steps all custom {every} steps.dump id x y z vx vy vz fx fy fz{state}
dump_modify steps sort id format float %.17g
run {steps}
{final}
"""


def last_thermo(log):
    """The last thermo row (step time pe ke etotal updates substeps)."""
    rows = [line.split() for line in log.splitlines()]
    rows = [r for r in rows if len(r) == 7 and r[0].isdigit()]
    return [float(w) for w in rows[-1]]


BINS = "cfl 0 accel 0.02 dtmax 0.05 bins 6 limiter no tend 0.2"


@pytest.fixture(scope="module")
def bins_all_and_active(ball):
    """forces all with a dump of every step; forces active with the forces of the
    steps STORED (no dump between them and the end)."""
    out = {}
    log = lmp_mpi(1, script(f"disph/kdk {BINS} forces all", 2000), str(ball))
    out["all"] = (read_steps(ball / "steps.dump"), last_thermo(log))
    log = lmp_mpi(1, script(f"disph/kdk {BINS} forces active", 2000, every=1000, store=True),
                  str(ball))
    out["active"] = (read_last_dump(ball / "final.dump"), last_thermo(log))
    return out


def test_forces_active_leaves_the_trajectories_of_the_ball_unchanged(bins_all_and_active):
    """The integrator uses the force of a particle only when its step ends, and
    grav/cut with forces active skips only the pairs of two inactive particles: the
    positions are those of forces all to the bit. On a step that tallies no energy
    an active particle gets its whole force and an inactive one none."""
    snaps_all, th_all = bins_all_and_active["all"]
    final, th_act = bins_all_and_active["active"]
    last = int(th_all[0])
    assert th_act[0] == last > max(STORED)
    # the bins did spread: fewer particle-updates than sub-steps x N, the same in both
    updates, substeps = th_act[5], th_act[6]
    assert updates < 0.9 * substeps * N_BALL
    assert th_act[5:] == th_all[5:]
    for c in ("x", "y", "z"):
        assert np.array_equal(final[c], snaps_all[-1][c])
    inactive = 0
    for s in STORED:
        snap = snaps_all[s]
        # just kicked: the particles whose new step begins at the present tick
        begin = snap["f_integrate[4]"]
        active = begin == begin.max()
        inactive += np.count_nonzero(~active)
        for k, c in enumerate(("fx", "fy", "fz")):
            f = final[f"f_s{s}[{k + 1}]"]
            assert np.array_equal(f[active], snap[c][active])
            assert np.all(f[~active] == 0.0)
    assert inactive > N_BALL / 2
    # the energy the thermo tallies at the end is the complete one
    assert th_act[2] == th_all[2]


@pytest.mark.parametrize("newton", ["on", "off"])
def test_forces_active_on_two_ranks_agrees_with_one(ball, bins_all_and_active, newton):
    """The pairs with a ghost: with newton on computed on one rank for both
    members, with newton off by each owner for its own. Positions and the forces
    of the active particles at the steps STORED as on one rank."""
    log = lmp_mpi(2, script(f"disph/kdk {BINS} forces active", 2000, newton, every=1000,
                            store=True), str(ball))
    assert ranks(log) == 2
    snaps_all, th_all = bins_all_and_active["all"]
    one = bins_all_and_active["active"][0]
    two = read_last_dump(ball / "final.dump")
    for c in ("x", "y", "z"):
        assert np.abs(two[c] - one[c]).max() < 1e-12
    fscale = np.abs(snaps_all[0]["fx"]).max()
    for s in STORED:
        begin = snaps_all[s]["f_integrate[4]"]
        active = begin == begin.max()
        for k in (1, 2, 3):
            name = f"f_s{s}[{k}]"
            assert np.abs(two[name] - one[name])[active].max() < 1e-12 * fscale
    assert last_thermo(log)[5:] == th_all[5:]


def test_grav_long_filters_its_pairs_and_computes_kspace_for_all(ball):
    """grav/long + MSM with forces active: the trajectories of forces all to the
    bit; at the steps STORED the active particles get their whole force, the
    inactive ones the kspace part only (not zero, not their whole force)."""
    log = lmp_mpi(1, script(f"disph/kdk {BINS} forces all", 2000, gravity="msm"), str(ball))
    snaps = read_steps(ball / "steps.dump")
    lmp_mpi(1, script(f"disph/kdk {BINS} forces active", 2000, every=1000, store=True,
                      gravity="msm"), str(ball))
    final = read_last_dump(ball / "final.dump")
    assert len(snaps) == last_thermo(log)[0] + 1 > max(STORED)
    for c in ("x", "y", "z"):
        assert np.array_equal(final[c], snaps[-1][c])
    for s in STORED:
        begin = snaps[s]["f_integrate[4]"]
        active = begin == begin.max()
        assert 0 < np.count_nonzero(active) < N_BALL
        f = np.stack([final[f"f_s{s}[{k}]"] for k in (1, 2, 3)], axis=1)
        f_all = np.stack([snaps[s][c] for c in ("fx", "fy", "fz")], axis=1)
        assert np.array_equal(f[active], f_all[active])
        kspace_only = np.linalg.norm(f[~active], axis=1)
        assert np.all(kspace_only > 0.0)
        assert np.all(np.linalg.norm(f[~active] - f_all[~active], axis=1) > 1e-3 * kspace_only)


def kspace_run(where, ball, integrate, nprocs=1):
    """The ball with grav/long + MSM to t = 0.2; with kspace sync the kspace force of
    fix disph/kdk (kspace_modify compute no). Returns the final positions and the
    energy error."""
    where.mkdir()
    (where / "ball_q.data").write_bytes((ball / "ball_q.data").read_bytes())
    text = script(f"disph/kdk {integrate}", 2000, gravity="msm")
    if "kspace sync" in integrate:
        text = text.replace("kspace_modify cutoff/adjust no", "kspace_modify compute no cutoff/adjust no")
    rows = [r.split() for r in lmp_mpi(nprocs, text, str(where)).splitlines()]
    rows = [[float(w) for w in r] for r in rows if len(r) == 7 and r[0].isdigit()]
    final = read_last_dump(where / "steps.dump")
    x = np.stack([final[c] for c in "xyz"], axis=1)
    return x, abs(rows[-1][4] - rows[0][4]) / abs(rows[0][4])


def test_kspace_force_on_the_largest_step(ball, tmp_path):
    """kspace sync: the MSM force is computed at the full synchronisations only and
    kicked over the largest step in two halves (as TreePM codes kick with their PM
    force). With one step for all that is the run of kspace substep; with bins 6
    the trajectories stay within the difference the long-range force's variation
    over dt_max makes, 1 and 2 ranks agree to round-off. Measured (t = 0.2):
    energy error 3.8e-7 (substep) and 2.9e-6 (sync), positions 1.7e-6 apart;
    about 5 kspace evaluations instead of 57."""
    one = "cfl 0 accel 0.02 dtmax 0.05 bins 0 tend 0.2"
    x_sub0, e_sub0 = kspace_run(tmp_path / "sub0", ball, one)
    x_sync0, e_sync0 = kspace_run(tmp_path / "sync0", ball, one + " kspace sync")
    assert np.abs(x_sync0 - x_sub0).max() <= 1e-12
    assert e_sync0 == pytest.approx(e_sub0, rel=1e-6)
    x_sub, e_sub = kspace_run(tmp_path / "sub6", ball, BINS)
    x_sync, e_sync = kspace_run(tmp_path / "sync6", ball, BINS + " kspace sync")
    x_sync2, _ = kspace_run(tmp_path / "sync6np2", ball, BINS + " kspace sync", nprocs=2)
    print(f"energy error: substep {e_sub:.2e}, sync {e_sync:.2e}; largest position difference "
          f"{np.abs(x_sync - x_sub).max():.2e}")
    assert 0.0 < np.abs(x_sync - x_sub).max() < 2e-5
    assert e_sync < 1e-5
    assert np.abs(x_sync2 - x_sync).max() <= 1e-12


def test_kspace_sync_needs_kspace_compute_no(ball, tmp_path):
    (tmp_path / "ball_q.data").write_bytes((ball / "ball_q.data").read_bytes())
    with pytest.raises(RuntimeError, match=r"kspace sync computes the kspace force itself .* "
                                           r"add kspace_modify compute no"):
        lmp_mpi(1, script(f"disph/kdk {BINS} kspace sync", 1, gravity="msm"), str(tmp_path))


def test_one_step_for_all_is_velocity_verlet(ball):
    """bins 0 with dtmax: the kick-drift-kick of fix nve with the same step."""
    dt = 0.004
    lmp_mpi(1, script(f"disph/kdk cfl 0 dtmax {dt} forces active", 50), str(ball))
    kdk = read_last_dump(ball / "steps.dump")
    lmp_mpi(1, script("nve", 50, timestep=dt), str(ball))
    nve = read_last_dump(ball / "steps.dump")
    assert np.abs(nve["x"]).max() > 0.5
    moved = np.abs(nve["x"] - read_steps(ball / "steps.dump")[0]["x"]).max()
    assert moved > 1e-3
    for c in ("x", "y", "z", "vx", "vy", "vz"):
        assert np.abs(kdk[c] - nve[c]).max() < 1e-14


def test_evrard_with_bins_and_forces_active_follows_one_step_for_all(tmp_path):
    """The Evrard collapse (533 particles, SSPH, direct gravity, t = 0.8, infall
    at about 0.8 of the free-fall speed) with fix disph/kdk: bins 8 limiter 2
    forces active against one step for all. Measured: 0.57 of the
    particle-updates, energy error 6.2e-3 against 1.9e-3, shell profiles within
    2.1 % (density), 1.0 % (entropic function), 0.008 (radial velocity)."""
    from sphdi import analysis
    from sphdi import gravity as gv

    edges = np.geomspace(0.08, 1.0, 6)
    out = {}
    for name, integrator in (("global", ""), ("bins", "bins 8 limiter 2 forces active")):
        directory = tmp_path / name
        th = gv.run_evrard(str(directory), n=500, scheme="ssph", gravity="direct", softening=0.12,
                           t_end=0.8, integrator=integrator)
        assert "halt" not in (directory / "in.evrard").read_text()
        assert th["time"][-1] == pytest.approx(0.8, abs=1e-12)
        out[name] = th, gv.radial_profiles(directory / "final.dump", edges)
    (th_g, g), (th_b, b) = out["global"], out["bins"]
    # one step for all updates every particle on every step
    assert th_g["updates"][-1] == th_g["substeps"][-1] * th_g["n"]
    assert th_b["updates"][-1] < 0.65 * th_g["updates"][-1]
    assert analysis.energy_error(th_g) < 4e-3
    assert analysis.energy_error(th_b) < 1.5e-2
    # the collapse is under way: infall in every shell, a dense centre
    assert np.all(g["vr"] < -0.1) and g["rho"][0] > 5.0
    assert np.array_equal(g["r"], b["r"])
    assert np.abs(b["rho"] / g["rho"] - 1).max() < 0.05
    assert np.abs(b["A"] / g["A"] - 1).max() < 0.03
    assert np.abs(b["vr"] - g["vr"]).max() < 0.02


def test_inactive_particles_follow_the_compression_with_forces_active(tmp_path):
    """forces active: an inactive particle keeps the sums of its last solve, but its
    density is predicted with its h (n h^3 constant), not kept at the h of the solve.
    The Evrard collapse (533 particles, SSPH, bins 8 limiter 2) after 12 sub-steps
    with forces active against forces all (which solves every particle at every
    sub-step). Measured: median density difference 9.7e-3 (inactive particles) and
    4.9e-4 (active ones); with the density kept at the solve's h it was 6.2e-2 and
    0.12 (the forces the active particles got from stale neighbors had moved the
    runs apart), and the energy error of the collapse at 2181 particles fell at
    first order with the step (6.4e-3, 2.1e-3, 7.7e-4 at cfl 0.3, 0.15, 0.075)
    where forces all falls at second order (4.1e-3, 8.9e-4, 2.1e-4)."""
    from sphdi import gravity as gv
    from sphdi import lammps_data
    from sphdi.scenes.evrard import evrard

    final = {}
    for forces in ("all", "active"):
        directory = tmp_path / forces
        directory.mkdir()
        scene = evrard(500, seed=1, box_half=8.0)
        lammps_data.write_data(str(directory / "evrard.data"), scene, "Evrard collapse",
                               atom_style="hybrid sph charge")
        text = gv.evrard_input("ssph", n=scene.n, box_half=8.0, softening=0.12, t_end=0.8,
                               gravity="direct", integrator=f"bins 8 limiter 2 forces {forces}",
                               thermo_every=1000)
        assert "run 100000000 post no" in text
        text = text.replace("run 100000000 post no", "run 12 post no").replace(
            "write_dump all custom final.dump id", "write_dump all custom final.dump id f_integrate[4]")
        lmp_mpi(1, text, str(directory))
        final[forces] = read_last_dump(directory / "final.dump")
    every, only = final["all"], final["active"]
    # active: just began a step (at the present tick) in either run
    began = [f["f_integrate[4]"] for f in (every, only)]
    active = (began[0] == began[0].max()) | (began[1] == began[1].max())
    assert 50 < np.count_nonzero(~active) and 50 < np.count_nonzero(active)
    diff = np.abs(only["rho"] / every["rho"] - 1.0)
    print(f"median density difference: inactive {np.median(diff[~active]):.2e}, active "
          f"{np.median(diff[active]):.2e}")
    assert np.median(diff[~active]) < 2e-2
    assert np.median(diff[active]) < 3e-3


def test_kspace_sync_with_one_step_for_all_is_the_substep_run_with_gas(tmp_path):
    """The Evrard collapse (533 particles, SSPH, grav/long + MSM, t = 0.4) with one
    step for all: kspace sync (the kspace force kicked by the fix, in the velocities
    the SPH forces see predicted with it) gives the run of kspace substep to
    round-off."""
    from sphdi import gravity as gv

    final = {}
    for name, integrator, modify in (("substep", "", ""), ("sync", "kspace sync", "compute no")):
        directory = tmp_path / name
        th = gv.run_evrard(str(directory), n=500, scheme="ssph", gravity="msm", softening=0.12,
                           t_end=0.4, integrator=integrator, msm_modify=modify, accuracy=1e-3 / 500)
        assert th["time"][-1] == pytest.approx(0.4, abs=1e-12)
        final[name] = read_last_dump(directory / "final.dump")
    for c in ("x", "y", "z", "vx", "vy", "vz", "u"):
        a, b = final["substep"][c], final["sync"][c]
        assert np.abs(a - b).max() <= 1e-10 * np.abs(a).max(), c


def test_evrard_input_refuses_fix_disph_dt_keywords_with_fix_disph_kdk():
    from sphdi import gravity as gv

    with pytest.raises(ValueError, match="dt_keywords"):
        gv.evrard_input(integrator="bins 4", dt_keywords="accel 0.1")
