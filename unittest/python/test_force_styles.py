"""The SPH-DI pair styles through the stages of LAMMPS' force-style harness
(force_styles.py): the same forces, virial and energies after run 0 and after 4
steps of fix nve with newton on and off, after write_restart/read_restart (with and
without pair_modify nofdotr) and after write_data/read_data, and the pair energy
equal to the sum of its per-atom energies. The reference values in
unittest/force-styles/tests/*.yaml are regression data of the current physics;
what the stages assert is that every route into a run gives the same numbers."""
import os

import pytest

import force_styles as fs

CASES = fs.yaml_files()


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    return str(tmp_path_factory.mktemp("force_styles"))


def _stage_errors(measured, cfg, prefix, eps, force_eps=None):
    failures = fs.compare(measured, cfg, prefix, eps, force_eps)
    assert not failures, f"{cfg['basename']} {prefix}: largest errors {failures} > epsilon {eps}"


@pytest.mark.parametrize("name", CASES)
@pytest.mark.parametrize("newton", [True, False], ids=["newton_on", "newton_off"])
def test_init_and_run(name, newton, workdir):
    cfg = fs.load(name)
    eps = float(cfg["epsilon"])
    stages = fs.Stages(cfg, os.path.join(workdir, "on" if newton else "off"))
    os.makedirs(os.path.dirname(stages.base), exist_ok=True)
    try:
        _stage_errors(stages.init(newton), cfg, "init", eps * (1 if newton else 3))
        run = stages.run()
        _stage_errors(run, cfg, "run", eps, 5 * eps)
        total = run["vdwl"] + run["coul"]
        assert float(fs.relative_error(total, run["pe_atom_sum"])) <= eps
    finally:
        stages.close()


@pytest.mark.parametrize("name", CASES)
def test_restart_and_data(name, workdir):
    cfg = fs.load(name)
    eps = float(cfg["epsilon"])
    stages = fs.Stages(cfg, workdir)
    try:
        stages.init(True)
        _stage_errors(stages.restart(), cfg, "init", eps)
        _stage_errors(stages.restart(nofdotr=True), cfg, "init", eps)
        _stage_errors(stages.data(), cfg, "init", eps)
    finally:
        stages.close()


def test_every_style_has_a_file():
    styles = {fs.load(n)["pair_style"].split()[0] for n in CASES}
    assert {"disph", "grav/cut"} <= styles
