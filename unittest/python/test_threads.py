"""OpenMP threads (package omp N): pair disph, fix disph/h's h solve and sums and its
neighbor list give on 2 threads the results of 1 thread (h and the sums to the bit,
forces, energy rates and the virial to round-off), also on 2 threads x 2 MPI ranks,
and a run maps one OpenMP runtime, the one liblammps brings."""
import os
import re
import subprocess
import sys

import numpy as np
import pytest

from mpi_run import lmp_mpi, ranks, read_last_dump
from sphdi import lammps_data, scenes

COLUMNS = ["x", "y", "z", "vx", "vy", "vz", "fx", "fy", "fz", "c_de", "c_st[1]", "c_st[2]",
           "c_vir[1]", "c_vir[2]", "c_vir[4]"]
# the first forces: on 2 threads (a step that tallies the per-atom virial, as every
# step of a setup with compute stress/atom does, has the pairs on one thread)
RUN0_COLUMNS = ["fx", "fy", "fz", "c_de", "c_st[1]", "c_st[2]"]
SUMS = ["c_st[1]", "c_st[2]"]    # h, n: the solve of each particle is its own
# (scheme, pair keywords): the viscosity switches (the Balsara factor, the
# time-dependent alpha with its signal velocity) and the conduction
CASES = [("disph", "switch cd10 conduction 1 price"),
         ("ssph", "switch balsara conduction 1 velocity"),
         ("disph", "switch mm97")]


@pytest.fixture(scope="module")
def glass(tmp_path_factory):
    """The 3-D Sod tube on the package's glass (1944 particles, ~5000 ghosts)."""
    d = tmp_path_factory.mktemp("threads")
    lammps_data.write_data(d / "scene.data", scenes.sod(n_left=12, dimension=3, lattice_kind="glass"))
    return d


def script(formulation, pair_extra, threads, steps=8, integrate="sph"):
    return f"""package omp {threads}
units lj
atom_style sph
atom_modify map array
read_data scene.data
pair_style disph {formulation} viscosity 1 2 {pair_extra}
pair_coeff * * 1.4
fix h all disph/h 50
fix integrate all {integrate}
compute st all disph/atom h n
compute de all property/atom desph
neighbor 0.05 bin
neigh_modify every 1 delay 0 check yes
timestep 0.004
thermo_style custom step pe press
thermo_modify format float %.17g
thermo {steps}
run 0
write_dump all custom run0.dump id {' '.join(RUN0_COLUMNS)} modify sort id format float %.17g
compute vir all stress/atom NULL pair
run {steps}
write_dump all custom final.dump id {' '.join(COLUMNS)} modify sort id format float %.17g
"""


def rel_diff(a, b, columns):
    return max(np.abs(a[c] - b[c]).max() / max(np.abs(a[c]).max(), 1e-300) for c in columns)


def thermo(log):
    """(pe, press) of every thermo row."""
    return np.array([[float(w) for w in m.groups()]
                     for m in re.finditer(r"^\s+\d+\s+(\S+)\s+(\S+)\s*$", log, re.M)])


def run(d, nprocs, formulation, pair_extra, threads, integrate="sph"):
    log = lmp_mpi(nprocs, script(formulation, pair_extra, threads, integrate=integrate), str(d))
    assert ranks(log) == nprocs
    assert threads == 1 or f"set {threads} OpenMP thread(s) per MPI task" in log
    return read_last_dump(d / "run0.dump"), read_last_dump(d / "final.dump"), thermo(log)


def expect_one_and_two_threads_agree(glass, formulation, pair_extra, integrate="sph"):
    one0, one, one_thermo = run(glass, 1, formulation, pair_extra, 1, integrate)
    two0, two, two_thermo = run(glass, 1, formulation, pair_extra, 2, integrate)
    # the solve of each particle does not depend on the threads: h and n to the bit
    for c in SUMS:
        assert np.array_equal(one0[c], two0[c]), c
    # forces and energy rates: the same sums in another order
    assert rel_diff(one0, two0, RUN0_COLUMNS) < 1e-13
    # after 8 steps (the system moved: the forces are not those of the start)
    assert rel_diff(one0, one, ["fx", "c_de"]) > 1e-6
    assert rel_diff(one, two, COLUMNS) < 1e-11
    assert np.allclose(one_thermo, two_thermo, rtol=1e-12, atol=0)


@pytest.mark.parametrize("formulation,pair_extra", CASES)
def test_two_threads_give_the_serial_results(glass, formulation, pair_extra):
    expect_one_and_two_threads_agree(glass, formulation, pair_extra)


def test_two_threads_with_time_bins_and_forces_of_the_active_particles(glass):
    """fix disph/kdk with time bins and forces active: pairs with inactive members
    and the kept sums of inactive particles on 2 threads as on 1."""
    expect_one_and_two_threads_agree(glass, "disph", "switch balsara",
                                     "disph/kdk cfl 0.3 bins 6 limiter 1 forces active")


@pytest.mark.parametrize("formulation,pair_extra", CASES[:2])
def test_threads_times_ranks_give_the_serial_results(glass, formulation, pair_extra):
    _, serial, serial_thermo = run(glass, 1, formulation, pair_extra, 1)
    _, both, both_thermo = run(glass, 2, formulation, pair_extra, 2)
    assert rel_diff(serial, both, COLUMNS) < 1e-10
    assert np.allclose(serial_thermo, both_thermo, rtol=1e-10, atol=0)


ONE_RUNTIME = """
import sys, sphdi
lmp = sphdi.lammps(cmdargs=["-log", "none", "-nocite", "-screen", "none"])
lmp.commands_string(open(sys.argv[1]).read())
with open("/proc/self/maps") as fh:
    gomp = {line.split()[-1] for line in fh if "libgomp" in line}
plugin = any("sphdiplugin" in line for line in open("/proc/self/maps"))
print("GOMP", len(gomp), plugin, lmp.extract_setting("nthreads"), *sorted(gomp))
"""


def test_a_run_maps_one_openmp_runtime(glass):
    """The plugin is linked against the OpenMP runtime liblammps loads (the wheel's
    bundled libgomp): a threaded run of the plugin in Python maps exactly one."""
    (glass / "in.maps").write_text(script("disph", "switch balsara", 2, steps=2))
    out = subprocess.run([sys.executable, "-c", ONE_RUNTIME, "in.maps"], cwd=glass, capture_output=True,
                         text=True, check=True, env=dict(os.environ, OMP_NUM_THREADS="1")).stdout
    count, plugin, nthreads, *paths = re.search(r"^GOMP (.*)$", out, re.M)[1].split()
    assert plugin == "True" and nthreads == "2"
    assert count == "1", paths
