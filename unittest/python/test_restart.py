"""write_restart / read_restart continues a run to round-off: 2N steps in one run
against N steps, write_restart, read_restart (a new process) and N steps, with the
CFL step of fix disph/dt, with and without a time-based dump that the steps land on."""
import numpy as np
import pytest

import sph_setup as S
from mpi_run import lmp_mpi, read_last_dump

COLUMNS = ["x", "y", "z", "vx", "vy", "vz", "c_st[1]", "c_st[5]"]    # h and u
STEPS = 12


@pytest.fixture(scope="module")
def data_dir(tmp_path_factory):
    """A random 3-D gas (perturbed lattice, random velocities and energies)."""
    return S.write_random_gas(tmp_path_factory.mktemp("restart"), 7, seed=5)


def script(setup, steps, dumptimes, tail=""):
    # the dump's output times 0.01, 0.02, ...: a few steps of each run land on one
    dump = ("dump snap all custom 1 snap.*.dump id x\ndump_modify snap every/time 0.01" if dumptimes == "yes"
            else "")
    return S.restart_script(setup, "pair_style disph disph viscosity 1 3 switch balsara", f"""{dump}
thermo_style custom step time dt f_dt pe
thermo_modify format float %.17g
thermo 1
run {steps}
write_dump all custom final.dump id {' '.join(COLUMNS)} modify sort id format float %.17g
{tail}
""", dt_keywords=f" dumptimes {dumptimes}")


def thermo_rows(log):
    """step -> (time, dt, f_dt, pe) of the thermo rows (the last one of a step)."""
    rows = {}
    for line in log.splitlines():
        words = line.split()
        if len(words) == 5 and words[0].isdigit():
            rows[int(words[0])] = [float(w) for w in words[1:]]
    return rows


@pytest.mark.parametrize("nprocs", [1, 2])
@pytest.mark.parametrize("dumptimes", ["yes", "no"])
def test_restart_continues_to_round_off(data_dir, tmp_path, dumptimes, nprocs):
    for name in ("continuous", "restarted"):
        (tmp_path / name).mkdir()
        (tmp_path / name / "gas.data").write_bytes((data_dir / "gas.data").read_bytes())
    log_cont = lmp_mpi(nprocs, script("read_data gas.data", 2 * STEPS, dumptimes), str(tmp_path / "continuous"))
    lmp_mpi(nprocs, script("read_data gas.data", STEPS, dumptimes, "write_restart half.restart"),
            str(tmp_path / "restarted"))
    log_rest = lmp_mpi(nprocs, script("read_restart half.restart", STEPS, dumptimes), str(tmp_path / "restarted"))
    a = read_last_dump(f"{tmp_path}/continuous/final.dump")
    b = read_last_dump(f"{tmp_path}/restarted/final.dump")
    cont, rest = thermo_rows(log_cont), thermo_rows(log_rest)
    assert max(cont) == max(rest) == 2 * STEPS
    for step in (STEPS, 2 * STEPS):    # the restarted run's setup, and the end
        # time, dt, and pe (the thermal energy, tallied by pair disph)
        for k in (0, 1, 3):
            assert rest[step][k] == pytest.approx(cont[step][k], rel=1e-14, abs=0), (step, k)
    for c in COLUMNS:
        assert np.abs(a[c] - b[c]).max() <= 1e-14 * np.abs(a[c]).max(), c


def test_a_changed_state_is_not_continued(data_dir, tmp_path):
    """The saved state is used only where nothing changed: after read_restart and a
    new internal energy the setup starts as a fresh run (vest = v), and says nothing."""
    (tmp_path / "gas.data").write_bytes((data_dir / "gas.data").read_bytes())
    lmp_mpi(1, script("read_data gas.data", STEPS, "no", "write_restart half.restart"), str(tmp_path))
    continued = lmp_mpi(1, script("read_restart half.restart", 1, "no"), str(tmp_path))
    changed = lmp_mpi(1, script("read_restart half.restart\nset type 1 sph/e 0.002", 1, "no"), str(tmp_path))
    message = "Fix disph/h: the run continues the saved state of the last step"
    assert message in continued and message not in changed
