"""fix disph/kdk: the kick-drift-kick integrator with one step for all particles
(bins 0) and with individual power-of-two steps (time bins), on small 3-D gases."""
import numpy as np
import pytest

import sph_setup as S
from mpi_run import lmp_mpi, read_last_dump

# h, u, the bin, the tick the particle is kicked to, the end and the begin of its step
COLUMNS = ["x", "y", "z", "vx", "vy", "vz", "mass", "c_st[1]", "c_st[5]", "f_integrate[1]",
           "f_integrate[2]", "f_integrate[3]", "f_integrate[4]"]
TICKS = 2 ** 30    # ticks per dt_max (sphdi_timebins.h)


@pytest.fixture(scope="module")
def gas(tmp_path_factory):
    """A random 3-D gas (perturbed lattice, random velocities and energies)."""
    return S.write_random_gas(tmp_path_factory.mktemp("kdk_gas"), 7, seed=5)


@pytest.fixture(scope="module")
def hot_spot(tmp_path_factory):
    """A 8^3 gas at rest, u = 1, with u = 300 inside r < 0.15 of the centre: the
    central sound speed is 17 times the outer one, so the CFL steps span 4 bins."""
    directory = tmp_path_factory.mktemp("kdk_hot")
    x = S.perturbed_lattice(8, 3, jitter=0.2, seed=3)
    n = len(x)
    mass = np.full(n, 1.0 / n)
    r = np.linalg.norm(x - 0.5, axis=1)
    esph = mass * np.where(r < 0.15, 300.0, 1.0)
    lmp = S.build(x, np.zeros((n, 3)), mass, esph, 3, (1, 1, 1), nngb=40)
    lmp.command(f"write_data {directory}/gas.data")
    lmp.close()
    return directory


def script(integrate, steps, setup="read_data gas.data", dump_every=0, tail=""):
    pair = "" if setup.startswith("read_restart") else (
        "pair_style disph disph viscosity 1 3\npair_coeff * * 1.6666666666666667")
    dump = (f"dump steps all custom {dump_every} steps.dump id {' '.join(COLUMNS)}\n"
            "dump_modify steps sort id format float %.17g" if dump_every else "")
    return f"""
units lj
atom_style sph
atom_modify map array
{setup}
{pair}
fix h all disph/h 40
fix integrate all {integrate}
compute st all disph/atom
neighbor 0.02 bin
neigh_modify every 1 delay 0 check yes
timestep 1e-3
variable px equal mass(all)*vcm(all,x)
variable py equal mass(all)*vcm(all,y)
variable pz equal mass(all)*vcm(all,z)
thermo_style custom step time dt etotal v_px v_py v_pz f_integrate[1] f_integrate[2] f_integrate[6]
thermo_modify format float %.17g
thermo 1
{dump}
run {steps}
write_dump all custom final.dump id {' '.join(COLUMNS)} modify sort id format float %.17g
{tail}
"""


def thermo(log):
    """Rows of the thermo table (step time dt etotal px py pz updates substeps tick)."""
    rows = []
    for line in log.splitlines():
        words = line.split()
        if len(words) == 10 and words[0].isdigit():
            rows.append([float(w) for w in words])
    return np.array(rows)


def run(directory, integrate, steps, nprocs=1, **kwargs):
    return lmp_mpi(nprocs, script(integrate, steps, **kwargs), str(directory))


def read_steps(path):
    """Every snapshot of a text dump: a list of dicts of arrays (sorted by id)."""
    with open(path) as fh:
        lines = fh.read().splitlines()
    snaps, k = [], 0
    while k < len(lines):
        n = int(lines[k + 3])
        names = lines[k + 8].split()[2:]
        data = np.array([[float(w) for w in line.split()] for line in lines[k + 9:k + 9 + n]])
        snaps.append({name: data[:, c] for c, name in enumerate(names)})
        k += 9 + n
    return snaps


def test_one_step_for_all_conserves_momentum_and_counts_every_particle(gas, tmp_path):
    """bins 0: the forces of every pair are kicked over the same interval, so the
    momentum is conserved to round-off; every step updates every particle."""
    (tmp_path / "gas.data").write_bytes((gas / "gas.data").read_bytes())
    rows = thermo(run(tmp_path, "disph/kdk", 30))
    p = rows[:, 4:7]
    scale = np.abs(read_last_dump(tmp_path / "final.dump")["vx"]).sum() / 343
    assert np.abs(p - p[0]).max() <= 1e-13 * scale
    assert rows[-1, 7] == 343 * 30 and rows[-1, 8] == 30


def energy_error(directory, integrate, t_end):
    """|E(t_end) - E(0)| / E(0) and the largest |P(t_end) - P(0)| of a run that ends at t_end."""
    rows = thermo(run(directory, f"{integrate} tend {t_end}", 100000))
    assert rows[-1, 1] == pytest.approx(t_end, rel=1e-12)
    return abs(rows[-1, 3] - rows[0, 3]) / rows[0, 3], np.abs(rows[-1, 4:7] - rows[0, 4:7]).max()


@pytest.mark.parametrize("bins", ["", "bins 4"])
def test_energy_error_falls_at_second_order_with_the_step(gas, tmp_path, bins):
    """Halving the Courant number divides the energy error over a fixed time by
    about 4 (second order; this viscous random gas reaches it below cfl 0.15).
    Measured (t = 0.2): bins 0 9.1e-5 (cfl 0.15), 2.8e-5 (0.075); bins 4 8.9e-5,
    2.8e-5. With time bins a pair's force is kicked over different intervals for
    its two particles, so momentum is not conserved exactly, but its error falls
    as fast: bins 4 4.3e-6, 5.1e-7 (bins 0: round-off)."""
    (tmp_path / "gas.data").write_bytes((gas / "gas.data").read_bytes())
    coarse, p_coarse = energy_error(tmp_path, f"disph/kdk cfl 0.15 {bins}", 0.2)
    fine, p_fine = energy_error(tmp_path, f"disph/kdk cfl 0.075 {bins}", 0.2)
    print(f"{bins or 'bins 0'}: dE/E {coarse:.3g} {fine:.3g}, dP {p_coarse:.3g} {p_fine:.3g} (cfl 0.15, 0.075)")
    assert coarse / fine > 2.8
    assert coarse < 2e-4
    if bins:
        assert p_coarse > 1e-7    # not conserved exactly ...
        assert p_coarse / p_fine > 3.5    # ... but to second order
    else:
        assert max(p_coarse, p_fine) < 1e-15


def test_one_step_for_all_conserves_energy_as_fix_sph_with_fix_disph_dt(gas, tmp_path):
    """bins 0 against fix sph + fix disph/dt at the same Courant number: the same
    order of energy error (measured at cfl 0.15, t = 0.2: 9.1e-5 against 8.9e-5;
    fix sph gives the forces the half-step energy, this fix the predicted one)."""
    (tmp_path / "gas.data").write_bytes((gas / "gas.data").read_bytes())
    kdk, _ = energy_error(tmp_path, "disph/kdk cfl 0.15", 0.2)
    text = script("sph\nfix dt all disph/dt 0.15 tend 0.2", 100000).replace(
        "f_integrate[1] f_integrate[2] f_integrate[6]", "dt dt dt").replace(
        " f_integrate[1] f_integrate[2] f_integrate[3] f_integrate[4]", "")
    rows = thermo(lmp_mpi(1, text, str(tmp_path)))
    sph = abs(rows[-1, 3] - rows[0, 3]) / rows[0, 3]
    print(f"dE/E: disph/kdk {kdk:.3g}, fix sph + disph/dt {sph:.3g}")
    assert 0.5 < kdk / sph < 1.2


def test_uniform_gas_at_rest_stays_at_rest(tmp_path):
    x = S.perturbed_lattice(6, 3)
    n = len(x)
    mass = np.full(n, 1.0 / n)
    lmp = S.build(x, np.zeros((n, 3)), mass, mass * 1.0, 3, (1, 1, 1), nngb=40)
    lmp.command(f"write_data {tmp_path}/gas.data")
    lmp.close()
    run(tmp_path, "disph/kdk bins 6", 20)
    end = read_last_dump(tmp_path / "final.dump")
    assert np.abs(np.stack([end["vx"], end["vy"], end["vz"]])).max() < 1e-12
    assert np.allclose(end["c_st[5]"], 1.0, rtol=1e-12)


def check_bin_changes(snaps, ticks, levels_allowed):
    """A bin changes only for a particle synchronised at that tick (its new step
    starts on its own grid), or one woken by the limiter (its step then ends on the
    grid of the new bin within one new step); returns the number of wake-ups."""
    woken = 0
    for before, after, tick in zip(snaps[:-1], snaps[1:], ticks[1:]):
        changed = after["f_integrate[1]"] != before["f_integrate[1]"]
        for i in np.nonzero(changed)[0]:
            k = int(after["f_integrate[1]"][i])
            step = TICKS >> k
            if after["f_integrate[4]"][i] == tick:    # synchronised now: its step begins
                assert tick % step == 0 and after["f_integrate[3]"][i] == tick + step
            else:    # woken: only by the limiter, to a smaller step
                assert levels_allowed and k > before["f_integrate[1]"][i]
                end = after["f_integrate[3]"][i]
                assert end % step == 0 and tick < end <= tick + step
                woken += 1
    return woken


def interacting_bin_gaps(snap):
    """|k_i - k_j| of the pairs with r < max(2h_i, 2h_j) in the periodic unit box."""
    x = np.stack([snap["x"], snap["y"], snap["z"]], 1)
    d = x[:, None, :] - x[None, :, :]
    d -= np.round(d)
    r = np.linalg.norm(d, axis=2)
    h = snap["c_st[1]"]
    pairs = (r < 2 * np.maximum(h[:, None], h[None, :])) & (r > 0)
    k = snap["f_integrate[1]"]
    return np.abs(k[:, None] - k[None, :])[pairs]


@pytest.mark.parametrize("limiter", ["no", "1"])
def test_bins_change_on_synchronised_ticks_and_the_limiter_holds(hot_spot, tmp_path, limiter):
    (tmp_path / "gas.data").write_bytes((hot_spot / "gas.data").read_bytes())
    log = run(tmp_path, f"disph/kdk bins 6 limiter {limiter}", 40, dump_every=1)
    rows = thermo(log)
    snaps = read_steps(tmp_path / "steps.dump")
    assert len(snaps) == len(rows) == 41
    woken = check_bin_changes(snaps, rows[:, 9], limiter != "no")
    gaps = np.concatenate([interacting_bin_gaps(s) for s in snaps])
    bins = np.concatenate([s["f_integrate[1]"] for s in snaps])
    print(f"limiter {limiter}: bins {bins.min():.0f}..{bins.max():.0f}, largest gap {gaps.max():.0f}, "
          f"wake-ups {woken}, updates {rows[-1, 7]:.0f} of {512 * 40}")
    assert bins.max() - bins.min() >= 3    # the hot spot takes smaller steps
    if limiter == "no":
        assert gaps.max() > 1    # so the limiter has something to do
    else:
        assert gaps.max() <= 1
        assert woken > 0    # the blast wave reaches particles mid-step
    # fewer updates than one step for all
    assert rows[-1, 7] < 512 * 40


@pytest.mark.parametrize("forces", ["all", "active"])
def test_one_and_two_ranks_agree(hot_spot, tmp_path, forces):
    out = {}
    for nprocs in (1, 2):
        where = tmp_path / f"np{nprocs}"
        where.mkdir()
        (where / "gas.data").write_bytes((hot_spot / "gas.data").read_bytes())
        run(where, f"disph/kdk bins 6 limiter 1 forces {forces}", 40, nprocs=nprocs)
        out[nprocs] = read_last_dump(where / "final.dump")
    for c in COLUMNS:
        assert np.abs(out[1][c] - out[2][c]).max() <= 1e-10 * max(np.abs(out[1][c]).max(), 1e-300), c


@pytest.mark.parametrize("limiter", ["1", "2"])
def test_the_limiter_pushing_from_the_deep_bins_gives_the_bins_of_gathering(hot_spot, tmp_path, limiter):
    """limitpass push (the default: only the particles more than `limiter` bins deep
    raise their neighbors, the bounds on ghost atoms go to their owners) finds the
    same bins as limitpass gather (every particle takes the largest bound of its
    neighbors, repeated until none changes) at every sub-step, on 1 and 2 ranks,
    with wake-ups: the same least bins of the rule, so the same run to the bit."""
    snaps = {}
    for nprocs, mode in ((1, "gather"), (1, "push"), (2, "push"), (2, "gather")):
        where = tmp_path / f"{mode}{nprocs}"
        where.mkdir()
        (where / "gas.data").write_bytes((hot_spot / "gas.data").read_bytes())
        log = run(where, f"disph/kdk bins 6 limiter {limiter} limitpass {mode} forces active", 40,
                  nprocs=nprocs, dump_every=1)
        rows = thermo(log)
        snaps[mode, nprocs] = read_steps(where / "steps.dump")
        assert len(snaps[mode, nprocs]) == 41
        if (mode, nprocs) == ("gather", 1):
            assert check_bin_changes(snaps[mode, nprocs], rows[:, 9], True) > 0    # it wakes particles
    reference = snaps["gather", 1]
    for key in (("push", 1),):
        for a, b in zip(reference, snaps[key]):
            for c in COLUMNS:
                assert np.array_equal(a[c], b[c]), (key, c)
    # two ranks: the same bins at every sub-step, the state to round-off
    for key in (("push", 2), ("gather", 2)):
        for a, b in zip(reference, snaps[key]):
            for c in ("f_integrate[1]", "f_integrate[2]", "f_integrate[3]", "f_integrate[4]"):
                assert np.array_equal(a[c], b[c]), (key, c)
            for c in COLUMNS:
                assert np.abs(a[c] - b[c]).max() <= 1e-10 * max(np.abs(a[c]).max(), 1e-300), (key, c)


@pytest.mark.parametrize("nprocs, forces", [(1, "all"), (2, "all"), (1, "active"), (2, "active")])
def test_restart_in_the_middle_of_the_bins_continues_to_round_off(hot_spot, tmp_path, nprocs, forces):
    """2N sub-steps in one run against N, write_restart (at a tick where only some
    particles are synchronised), read_restart in a new process, N (with forces
    active the sums the inactive particles keep are in the restart file too)."""
    integrate = f"disph/kdk bins 6 limiter 1 forces {forces}"
    for name in ("continuous", "restarted"):
        (tmp_path / name).mkdir()
        (tmp_path / name / "gas.data").write_bytes((hot_spot / "gas.data").read_bytes())
    run(tmp_path / "continuous", integrate, 30, nprocs=nprocs)
    first = thermo(run(tmp_path / "restarted", integrate, 15, nprocs=nprocs, tail="write_restart half.restart"))
    assert first[-1, 9] % TICKS != 0    # mid-way through the bins
    run(tmp_path / "restarted", integrate, 15, nprocs=nprocs, setup="read_restart half.restart")
    a = read_last_dump(tmp_path / "continuous" / "final.dump")
    b = read_last_dump(tmp_path / "restarted" / "final.dump")
    for c in COLUMNS:
        assert np.abs(a[c] - b[c]).max() <= 1e-14 * max(np.abs(a[c]).max(), 1e-300), c


@pytest.mark.parametrize("integrate, message", [
    ("disph/kdk bins -1", r"bins must be an integer in \[0,29\] \(the deepest bin\), got -1"),
    ("disph/kdk bins 30", r"bins must be an integer in \[0,29\].*got 30"),
    ("disph/kdk bins two", r"bins must be an integer.*got two"),
    ("disph/kdk limiter -2", r"limiter must be an integer >= 0 \(bins\) or no, got -2"),
    ("disph/kdk limiter maybe", r"limiter must be .* or no, got maybe"),
    ("disph/kdk cfl 1.5", r"Fix disph/kdk: cfl must be in \[0,1\] \(0: no CFL limit\), got 1.5"),
    ("disph/kdk dtmax 0", r"dtmax must be > 0, got 0"),
    ("disph/kdk accel 0.1", r"keyword accel needs a gravity pair style"),
    ("disph/kdk bins", r"keyword 'bins' needs a value"),
    ("disph/kdk forces some", r"forces must be all or active, got some"),
    ("disph/kdk limitpass all", r"limitpass must be push or gather, got all"),
    ("disph/kdk kspace every", r"kspace must be substep or sync, got every"),
    ("disph/kdk kspace sync", r"kspace sync needs a kspace style"),
    ("disph/kdk binz 3", r"Fix disph/kdk: unknown keyword 'binz'"),
    ("disph/kdk cfl 0\nfix dt all disph/dt 0.3", r"Fix disph/kdk integrates .* remove fix disph/dt"),
    ("disph/kdk cfl 0", r"nothing limits the time step .* give dtmax"),
])
def test_bad_input_names_the_keyword_and_value(gas, tmp_path, integrate, message):
    (tmp_path / "gas.data").write_bytes((gas / "gas.data").read_bytes())
    with pytest.raises(RuntimeError, match=message):
        run(tmp_path, integrate, 1)


def test_sedov_blast_with_bins_and_limiter_matches_one_step_for_a_fifth_of_the_work(tmp_path):
    """3-D Sedov-Taylor blast (SSPH, 16 particles per unit length, 4000 particles) to
    r = 0.3: with bins 8 and the limiter the shock radius is that of one step for all
    (measured -1.9 % and -2.0 % of the exact radius) for 0.18 of the particle-updates;
    without the limiter the cold gas ahead of the shock is hit in the middle of long
    steps: the shock lags (-5.8 %) and the energy error is 30 times larger."""
    from sphdi import timebins_study

    kdk = timebins_study.INTEGRATORS[1:5]    # fix sph: test_one_step_for_all_conserves_energy...; not cfl 0.15
    rows = {r["integrator"]: r for r in timebins_study.study(16, 8, str(tmp_path), integrators=kdk)}
    one = rows["disph/kdk bins 0"]
    limited = rows["disph/kdk bins 8 limiter 2"]
    free = rows["disph/kdk bins 8 limiter no"]
    active = rows["disph/kdk bins 8 limiter 2 forces active"]
    print(timebins_study.table(list(rows.values())))
    # forces for the active particles only: the same blast (measured -1.9 %, dE/E 2.1e-3)
    assert abs(active["R_sim/R-1"] - limited["R_sim/R-1"]) < 0.005 and active["dE/E"] < 5e-3
    assert abs(limited["R_sim/R-1"] - one["R_sim/R-1"]) < 0.01 and abs(limited["R_sim/R-1"]) < 0.05
    assert limited["updates"] < 0.3 * one["updates"]
    assert limited["dE/E"] < 5e-3
    assert free["dE/E"] > 10 * limited["dE/E"]


def test_forces_for_the_active_particles_only(hot_spot, tmp_path):
    """forces active: pairs of two inactive particles are skipped, a pair with one
    active particle gives the force and the energy rate to that one only, fix
    disph/h solves the active particles only (the others keep their sums, with the
    h predicted along the flow and the density predicted with it). Momentum and energy are then conserved to the order
    of the scheme only; the state stays within the difference that time bins make
    anyway. Measured on the hot spot to t = 0.05 (bins 6, limiter 1): largest
    position difference from forces all 1.7e-3 (forces all against one step for
    all: 4.8e-3), energy error 6.6e-4 (forces all 2.8e-3, one step 2.3e-3),
    momentum error 8.0e-4 (forces all 3.4e-4). With bins 0 every particle is
    active: the run of forces all."""
    out, err = {}, {}
    for name, integrate in (("all", "bins 6 limiter 1"), ("active", "bins 6 limiter 1 forces active"),
                            ("one", ""), ("one_active", "forces active")):
        where = tmp_path / name
        where.mkdir()
        (where / "gas.data").write_bytes((hot_spot / "gas.data").read_bytes())
        rows = thermo(run(where, f"disph/kdk {integrate} tend 0.05", 100000))
        err[name] = abs(rows[-1, 3] - rows[0, 3]) / rows[0, 3], np.abs(rows[-1, 4:7] - rows[0, 4:7]).max()
        out[name] = read_last_dump(where / "final.dump")

    def largest_dx(a, b):
        return max(np.abs(out[a][c] - out[b][c]).max() for c in "xyz")

    print(err, largest_dx("all", "active"), largest_dx("all", "one"))
    assert largest_dx("one", "one_active") == 0.0
    assert 0.0 < largest_dx("all", "active") < 0.6 * largest_dx("all", "one")
    assert err["active"][0] < 1.5 * err["all"][0]
    assert err["active"][1] < 5 * err["all"][1]


def test_forces_active_refuses_a_time_dependent_switch(gas, tmp_path):
    (tmp_path / "gas.data").write_bytes((gas / "gas.data").read_bytes())
    text = script("disph/kdk bins 4 forces active", 1).replace("viscosity 1 3", "viscosity 1 3 switch mm97")
    with pytest.raises(RuntimeError, match=r"time-dependent viscosity switch is not available with fix disph/kdk "
                                           r"forces active"):
        lmp_mpi(1, text, str(tmp_path))


def rows_searched(log):
    """The rows of fix disph/h's list searched in the run (its end-of-run line)."""
    import re

    return float(re.search(r"([0-9.eE+]+) list rows searched", log)[1])


@pytest.mark.parametrize("nprocs, threads, limiter", [(1, 1, "1"), (2, 1, "1"), (1, 2, "1"), (1, 1, "no")])
def test_rows_on_demand_give_the_run_of_every_row(hot_spot, tmp_path, nprocs, threads, limiter):
    """forces active: fix disph/h's list bins the particles at each build but searches
    a row only when it is read (the active particles' for the h solve and the pairs,
    the pushing particles' for the limiter), from the positions of the build: the
    rows of a build of every row (fix disph/h rows all), so the same run to the bit
    (thermo and final state, with wake-ups), on 1 and 2 ranks and 2 threads. Rows
    searched, measured: 14686 of 15872 with limiter 1 (the pushes of the particles
    two bins deeper than others read most rows), 6884 of 15360 without the limiter:
    at most one per particle-update (6584) and the rows of the setup (512)."""
    logs, final = {}, {}
    for rows in ("needed", "all"):
        where = tmp_path / rows
        where.mkdir()
        (where / "gas.data").write_bytes((hot_spot / "gas.data").read_bytes())
        text = script(f"disph/kdk bins 6 limiter {limiter} forces active", 40).replace(
            "fix h all disph/h 40", f"fix h all disph/h 40 rows {rows}")
        logs[rows] = lmp_mpi(nprocs, f"package omp {threads}\n" + text, str(where))
        final[rows] = read_last_dump(where / "final.dump")
    a, b = thermo(logs["needed"]), thermo(logs["all"])
    assert len(a) == 41 and np.array_equal(a, b)
    updates = a[-1, 7]
    assert updates < 0.6 * 512 * 40    # not every particle is active at a time
    for c in COLUMNS:
        assert np.array_equal(final["needed"][c], final["all"][c]), c
    needed, every = rows_searched(logs["needed"]), rows_searched(logs["all"])
    print(f"{nprocs} ranks, {threads} threads, limiter {limiter}: rows searched {needed:.0f} of {every:.0f}, "
          f"{updates:.0f} updates")
    assert needed < every
    if limiter == "no":
        assert needed <= updates + 512 and needed < 0.5 * every
