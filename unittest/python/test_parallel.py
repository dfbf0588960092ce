"""Decomposition independence, newton on/off, and restart continuation: the same 20 steps on 1, 2 and 4 MPI ranks agree to 1e-10."""
import numpy as np
import pytest

import sph_setup as S
from mpi_run import lmp_mpi, ranks, read_last_dump

COLUMNS = ["x", "y", "z", "vx", "vy", "vz", "c_st[1]", "c_st[5]"]    # h and u


@pytest.fixture(scope="module")
def data_file(tmp_path_factory):
    """A random 3-D gas (perturbed lattice, random velocities and energies)."""
    return S.write_random_gas(tmp_path_factory.mktemp("parallel"), 8, seed=21)


def script(formulation, newton="on", steps=20, extra_before_run="", restart=None, switch="balsara", pair_extra=""):
    setup = f"read_restart {restart}" if restart else "read_data gas.data"
    pair = "" if restart else (f"pair_style disph {formulation} viscosity 1 3 switch {switch} {pair_extra}\n"
                               "pair_coeff * * 1.6666666666666667")
    return f"""
units lj
atom_style sph
newton {newton}
atom_modify map array
{setup}
{pair}
fix h all disph/h 40
fix integrate all sph
compute st all disph/atom
neighbor 0.02 bin
neigh_modify every 1 delay 0 check yes
timestep 0.002
thermo 10
{extra_before_run}
run {steps}
write_dump all custom final.dump id {' '.join(COLUMNS)} modify sort id format float %.17g
"""


def max_rel_diff(a, b):
    return max(np.abs(a[c] - b[c]).max() / max(np.abs(a[c]).max(), 1e-300) for c in COLUMNS)


def run(tmpdir, nprocs, text):
    out = lmp_mpi(nprocs, text, str(tmpdir))
    return read_last_dump(f"{tmpdir}/final.dump"), out


@pytest.mark.parametrize("formulation", ["disph", "ssph"])
def test_ranks_and_newton_agree(data_file, formulation):
    ref, log = run(data_file, 1, script(formulation))
    assert ranks(log) == 1
    # the system moved: the comparison is not between identical initial states
    for nprocs, newton in [(2, "on"), (4, "on"), (2, "off"), (1, "off")]:
        other, log = run(data_file, nprocs, script(formulation, newton=newton))
        assert ranks(log) == nprocs
        diff = max_rel_diff(ref, other)
        assert diff < 1e-10, (nprocs, newton, diff)


def test_restart_continues_trajectory(data_file):
    two_runs, _ = run(data_file, 1, script("disph", steps=10, extra_before_run="run 10"))
    run(data_file, 2, script("disph", steps=10, extra_before_run="") +
        "write_restart half.restart\n")
    restarted, _ = run(data_file, 2, script("disph", steps=10, restart="half.restart"))
    # both continued from step 10 with a new setup; restart must not change anything
    assert max_rel_diff(two_runs, restarted) < 1e-10


@pytest.mark.parametrize("formulation,signal", [("disph", "price"), ("ssph", "velocity")])
def test_conduction_ranks_agree(data_file, formulation, signal):
    """The conduction term (pairs with ghosts on both owners' sides) is the same on
    1 and 2 ranks, and it changes the run (so the comparison can fail)."""
    extra = f"conduction 1 {signal}"
    ref, _ = run(data_file, 1, script(formulation, pair_extra=extra))
    other, log = run(data_file, 2, script(formulation, pair_extra=extra))
    assert ranks(log) == 2
    assert max_rel_diff(ref, other) < 1e-10
    plain, _ = run(data_file, 1, script(formulation))
    assert np.abs(plain["c_st[5]"] / ref["c_st[5]"] - 1).max() > 1e-4


def test_conduction_restarts(data_file):
    """The conduction keyword is in the restart file: a restarted run continues
    with it to round-off."""
    extra = "conduction 1 price"
    two_runs, _ = run(data_file, 1, script("disph", steps=10, extra_before_run="run 10", pair_extra=extra))
    run(data_file, 1, script("disph", steps=10, pair_extra=extra) + "write_restart half.restart\n")
    restarted, _ = run(data_file, 1, script("disph", steps=10, restart="half.restart"))
    assert max_rel_diff(two_runs, restarted) < 1e-10


def test_exponent_auto_restarts_with_the_chosen_k(data_file):
    """exponent auto: the k chosen at the first run is written to the restart file
    and used after read_restart (the energies have changed by then), so a restarted
    run continues to round-off."""
    extra = "exponent auto 2"    # u spans a factor ~4 in the gas: k ~ 0.5
    two_runs, log = run(data_file, 1, script("disph", steps=10, extra_before_run="run 10", pair_extra=extra))
    assert log.count("energy exponent k = ") == 1
    run(data_file, 1, script("disph", steps=10, pair_extra=extra) + "write_restart half.restart\n")
    restarted, _ = run(data_file, 1, script("disph", steps=10, restart="half.restart"))
    assert max_rel_diff(two_runs, restarted) < 1e-10

@pytest.mark.parametrize("switch", ["mm97", "cd10", "mm97 balsara yes"])
def test_ranks_agree_with_time_dependent_alpha(data_file, switch):
    """alpha_i migrates with its atom and reaches the ghosts: 1 and 2 ranks agree."""
    ref, _ = run(data_file, 1, script("disph", switch=switch))
    other, log = run(data_file, 2, script("disph", switch=switch))
    assert ranks(log) == 2
    assert max_rel_diff(ref, other) < 1e-10
