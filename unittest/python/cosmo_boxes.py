"""The comoving boxes of the cosmology tests: a script that writes start.dump,
end.dump, series.txt (time, a, energy) and a line "FINAL time a step", run on
1 or 2 ranks, and the module fixtures of its Einstein-de Sitter and flat
Lambda-CDM runs."""
import numpy as np
import pytest

from mpi_run import lmp_mpi, read_last_dump


def run_box(tmp_path_factory, name, nprocs, script):
    """Run ``script`` on ``nprocs`` ranks in a new directory ``name``; its log, the
    first and last snapshots, the series (one row per step) and the final t, a and step."""
    cwd = tmp_path_factory.mktemp(name)
    log = lmp_mpi(nprocs, script, str(cwd))
    final = [line.split() for line in log.splitlines() if line.startswith("FINAL")][0]
    series = np.loadtxt(cwd / "series.txt")
    series = series[np.unique(series[:, 0], return_index=True)[1]]    # step 0 of 'run 0' twice
    return dict(log=log, start=read_last_dump(cwd / "start.dump"), end=read_last_dump(cwd / "end.dump"),
                series=series, t=float(final[1]), a=float(final[2]), steps=int(final[3]))


def box_fixtures(script, prefix=""):
    """The module fixtures ``eds`` (Einstein-de Sitter, 1 rank), ``eds_2ranks`` (the
    same on 2 ranks) and ``lcdm`` (omega_m 0.3, omega_lambda 0.7) of the box
    ``script(omega_m=..., omega_lambda=...)``: ``eds, eds_2ranks, lcdm = box_fixtures(script)``."""

    def fixture(name, directory, nprocs, **cosmology):
        @pytest.fixture(scope="module", name=name)
        def run(tmp_path_factory):
            return run_box(tmp_path_factory, prefix + directory, nprocs, script(**cosmology))
        return run

    return (fixture("eds", "eds", 1), fixture("eds_2ranks", "eds2", 2),
            fixture("lcdm", "lcdm", 1, omega_m=0.3, omega_lambda=0.7))
