"""Expanding flows run with the default fix disph/h keywords: without hmax the
ghost cutoff follows the smoothing lengths (it grows ahead of time at a forced
reneighboring, or within the step where a particle needs more than it covers).

Each case is a separate `lmp` process (sphdi.extremes.run_case) on 1 and on 2 MPI
ranks: it must reach its end time, conserve kinetic + thermal energy to the
stated tolerance (the KDK integrator with a CFL step conserves it to O(dt^2),
not to round-off), grow the limit, and give the same numbers on both rank counts.
"""
import re

import numpy as np
import pytest

from sphdi import analysis, extremes, scenes

GROWN = re.compile(r"Fix disph/h: .* ghost cutoff 2 hcap = (\S+) \(grown (\d+) times in this run, (\d+) of them "
                   r"within a step\)")


def grown_in_main_run(workdir):
    """The limit and the growths of the run (the input makes one run)."""
    with open(f"{workdir}/log.lammps") as fh:
        lines = GROWN.findall(fh.read())
    assert len(lines) == 1, lines
    cutoff, growths, within = lines[0]
    return float(cutoff), int(growths), int(within)


def same_on_two_ranks(one, two):
    """Thermo columns (15 digits, every 10 steps) and the final snapshot (10 digits)."""
    assert one.steps == two.steps
    for key in ("ke", "etotal", "time"):
        a, b = np.asarray(one.thermo[key]), np.asarray(two.thermo[key])
        assert np.abs(a - b).max() <= 1e-12 * np.abs(a).max(), key
    s1, s2 = one.snapshots[-1], two.snapshots[-1]
    for key in ("x", "y", "vx", "vy", "c_e", "c_st[1]"):
        a, b = s1[key][np.argsort(s1["id"])], s2[key][np.argsort(s2["id"])]
        assert np.abs(a - b).max() <= 1e-9 * np.abs(a).max(), key


CASES = {
    # a 2-D ball of gas (802 particles) expanding into vacuum: h of the outer
    # particles grows 11-fold by t = 0.3; energy measured 7.2e-4
    "vacuum 2-D": (lambda: scenes.blob(n=64, dimension=2, length=3.0), 0.3, 2e-3),
    # Sedov blasts in periodic boxes (1088 and 1728 particles); energy measured
    # 2.7e-3 and 4.7e-3 (the step is set by the hottest particles)
    "blast 2-D": (lambda: scenes.sedov(n=32, dimension=2), 0.05, 5e-3),
    "blast 3-D": (lambda: scenes.sedov(n=12, dimension=3), 0.1, 1e-2),
}


@pytest.mark.parametrize("name", list(CASES))
def test_expanding_flow_runs_to_the_end_with_the_defaults(tmp_path, name):
    make_scene, t_end, energy_tolerance = CASES[name]
    scene = make_scene()
    cases = {n: extremes.run_case(scene, "disph", [t_end], str(tmp_path / f"np{n}"), nprocs=n)
             for n in (1, 2)}
    for n, case in cases.items():
        assert case.ok, (n, case.error)
        assert float(case.thermo["time"][-1]) == pytest.approx(t_end, rel=1e-9)
        assert analysis.energy_error(case.thermo) < energy_tolerance
        cutoff, growths, within = grown_in_main_run(case.workdir)
        assert growths > 0
        # the limit holds every smoothing length with room to spare
        h = case.snapshots[-1]["c_st[1]"]
        assert 2 * h.max() < cutoff
    same_on_two_ranks(cases[1], cases[2])
