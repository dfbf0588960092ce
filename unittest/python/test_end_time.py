"""fix disph/dt tend T: the steps are shortened so that one ends on T, and the run
stops there, whatever its step count, with and without time-based dumps; the step
on T (of fix disph/dt and of fix disph/kdk) prints the thermo row of the run's end."""
import numpy as np
import pytest

import sph_setup as S


def gas(tend_keywords, tmp_path, integrator=None):
    """The random gas with fix disph/dt ``tend_keywords``, or (``integrator``) with
    fix disph/kdk ``integrator`` in place of fix sph + fix disph/dt."""
    rng = np.random.default_rng(3)
    x = S.perturbed_lattice(6, 3, jitter=0.4, seed=3)
    N = len(x)
    mass = np.full(N, 1.0 / N)
    lmp = S.build(x, rng.normal(0, 0.5, (N, 3)), mass, mass * rng.uniform(0.5, 2.0, N), 3, (1, 1, 1), nngb=40)
    lmp.command(f"log {tmp_path}/log.lammps")
    if integrator is None:
        lmp.command(f"fix dt all disph/dt 0.3 {tend_keywords}")
    else:
        lmp.command("unfix integrate")
        lmp.command(f"fix integrate all disph/kdk cfl 0.3 {tend_keywords} {integrator}")
    return lmp


@pytest.mark.parametrize("dump", [False, True])
def test_run_stops_on_tend(tmp_path, dump):
    lmp = gas("tend 0.1537", tmp_path)
    if dump:    # output times 0.05, 0.1, 0.15 before tend, 0.2 after it
        lmp.command("compute e all sph/e/atom")
        lmp.command("compute esph all property/atom esph")
        # thermo evaluates the compute on other steps than the dumps
        lmp.command("compute et all reduce sum c_e")
        lmp.command("thermo_style custom step time c_et")
        lmp.command("thermo 7")
        lmp.command(f"dump snap all custom 1 {tmp_path}/snap.*.dump id x c_e c_esph")
        lmp.command("dump_modify snap every/time 0.05 format float %.17g")
    lmp.command("run 100000")
    time, step = lmp.get_thermo("time"), lmp.get_thermo("step")
    # the time is the sum of the steps, so the end is T up to the round-off of that sum
    assert time == pytest.approx(0.1537, rel=1e-14, abs=0)
    assert 5 < step < 100000
    if dump:
        written = sorted(tmp_path.glob("snap.*.dump"))
        assert len(written) == 4    # t = 0, 0.05, 0.1, 0.15
        # each snapshot's per-atom compute is of its own step (not of an earlier one)
        for path in written:
            columns = np.loadtxt(path, skiprows=9)
            assert np.array_equal(columns[:, 2], columns[:, 3]), path.name
    # a further run starts at T: it ends at once
    lmp.command("run 100")
    assert lmp.get_thermo("step") == step
    lmp.close()
    text = (tmp_path / "log.lammps").read_text()
    assert text.count(f"Fix disph/dt: the run ends at time {time:.15g} = tend at step {step:.0f}") == 1
    assert text.count("Fix disph/dt: the run starts at time 0.1537, at or after tend = 0.1537: it ends at once") == 1


def test_tend_beyond_the_run_is_not_reached(tmp_path):
    """A run of N steps that ends before T just ends after its N steps."""
    lmp = gas("tend 100", tmp_path)
    lmp.command("run 7")
    assert lmp.get_thermo("step") == 7 and lmp.get_thermo("time") < 100
    lmp.close()


def _rows(log_text, width):
    """The thermo rows of ``width`` numbers of a log."""
    rows = []
    for line in log_text.splitlines():
        words = line.split()
        if len(words) == width and words[0].isdigit():
            rows.append([float(w) for w in words])
    return rows


# fix disph/dt; fix disph/kdk with one step for all and with time bins, at a T
# after many steps and at a T inside the first step (the step on T is then the
# first of the run: LAMMPS' output set-up comes after that of the fixes)
END_CASES = [(None, 0.1537), ("", 0.1537), ("bins 4 limiter 2", 0.1537), ("", 0.005),
             ("bins 4 limiter 2", 0.005)]


@pytest.mark.parametrize("integrator, t_end", END_CASES)
def test_the_step_on_tend_prints_its_thermo_row(tmp_path, integrator, t_end):
    """The step that ends on T is a thermo step, with the energy of compute pe
    tallied on it (which LAMMPS requires of a thermo step): the log's row of the
    run's last step is at T and holds the state a run 0 afterwards prints."""
    lmp = gas(f"tend {t_end}", tmp_path, integrator)
    lmp.command("compute e all sph/e/atom")
    lmp.command("compute et all reduce sum c_e")
    lmp.command("thermo_style custom step time ke c_et pe")
    lmp.command("thermo_modify format float %.17g")
    lmp.command("thermo 1000")
    lmp.command("run 100000")
    lmp.command("run 0 post no")
    lmp.close()
    rows = _rows((tmp_path / "log.lammps").read_text(), 5)
    # the set-up of the run (step 0), its last step, the run 0
    assert [r[0] for r in rows][:1] == [0] and len(rows) == 3
    last, again = rows[1], rows[2]
    assert last[0] == again[0] >= (5 if t_end > 0.1 else 1)
    assert last[1] == pytest.approx(t_end, rel=1e-14, abs=0)
    # the same positions, velocities and energies: the same kinetic and thermal
    # energy to the bit, the potential energy (of a new neighbor list) to round-off
    assert last[1:4] == again[1:4]
    assert last[4] == pytest.approx(again[4], rel=1e-12, abs=1e-300)
