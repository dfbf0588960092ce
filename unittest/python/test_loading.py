"""The plugin loads into LAMMPS from Python and from lmp under mpirun."""
import subprocess

import pytest

import sphdi
from mpi_run import lmp_mpi, ranks

STYLES = [("pair", "disph"), ("fix", "disph/h"), ("fix", "disph/dt"), ("fix", "disph/kdk"), ("fix", "disph/cosmo"),
          ("compute", "disph/atom")]


def test_python_module_has_styles():
    lmp = sphdi.lammps()
    for category, name in STYLES:
        assert lmp.has_style(category, name), (category, name)
    assert lmp.has_style("pair", "sph/idealgas")
    lmp.close()


def test_plain_lammps_module_finds_plugin_and_mpi():
    """`import lammps` alone (no sphdi import, no LD_LIBRARY_PATH): the entry point
    registered by the sphdi package loads libmpi and points LAMMPS at the plugin."""
    code = ("import lammps; l = lammps.lammps(cmdargs=['-log','none','-screen','none']); "
            "print(l.has_style('pair','disph'))")
    env = {k: v for k, v in __import__("os").environ.items()
           if k not in ("LD_LIBRARY_PATH", "LAMMPS_PLUGIN_PATH")}
    out = subprocess.run([__import__("sys").executable, "-c", code], capture_output=True,
                         text=True, env=env, timeout=120)
    assert out.stdout.strip() == "True", out.stderr


@pytest.mark.parametrize("nprocs", [1, 2])
def test_lmp_under_mpirun_loads_plugin_without_warning(tmp_path, nprocs):
    log = lmp_mpi(nprocs, """
units lj
atom_style sph
region box block 0 4 0 4 0 4
create_box 1 box
create_atoms 1 random 64 4812 NULL
mass 1 1.0
set type 1 sph/e 1.0
pair_style disph disph
pair_coeff * * 1.4
fix h all disph/h 32 hmax 2.5
fix i all sph
run 0
""", str(tmp_path))
    assert ranks(log) == nprocs
    assert "Loaded 1 plugins from" in log
    assert "WARNING" not in log
    assert "compiled for LAMMPS version" not in log
