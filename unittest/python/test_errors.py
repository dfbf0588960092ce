"""Bad input stops LAMMPS with a message that names the problem."""
import re

import pytest

import sphdi

BASE = """
units lj
atom_style {style}
lattice sc 1.0
region box block 0 4 0 4 0 4
create_box 1 box
create_atoms 1 box
mass 1 {mass}
"""
GOOD = dict(style="sph", mass="1.0", e="set type 1 sph/e 1.0\nset type 1 sph/rho 1.0",
            pair="pair_style disph disph", coeff="pair_coeff * * 1.4",
            fix="fix h all disph/h 32", integrate="fix i all sph")


def run_script(**changes):
    p = dict(GOOD, **changes)
    lmp = sphdi.lammps()
    try:
        lmp.commands_string(BASE.format(style=p["style"], mass=p["mass"]) + "\n".join(
            [p["e"], p["pair"], p["coeff"], p["fix"], p["integrate"], "run 0 post no"]))
    finally:
        lmp.close()


def test_good_input_runs():
    run_script()


def test_switch_keywords_run():
    """The time-dependent switches with and without their keywords."""
    run_script(pair="pair_style disph disph switch mm97")
    run_script(pair="pair_style disph disph switch mm97 alpha_min 0.05 alpha_max 1.5 decay 0.2 balsara yes "
                    "exponent 0.5")
    run_script(pair="pair_style disph disph viscosity 1 2 switch cd10 alpha_max 1.5 decay 0.1 kernel wendland2")


def test_formulation_word_is_optional_and_defaults_to_disph():
    """Inside pair_style hybrid the word 'disph' would start a new sub-style, so
    DISPH can be written without it."""
    run_script(pair="pair_style disph viscosity 1 3")
    run_script(pair="pair_style disph")
    run_script(pair="pair_style hybrid/overlay disph viscosity 1 3", coeff="pair_coeff * * disph 1.4")


@pytest.mark.parametrize("changes,message", [
    (dict(coeff="pair_coeff * * 1.0"), r"gamma must be > 1, got 1\.0"),
    (dict(coeff="pair_coeff * * 0.5"), r"gamma must be > 1, got 0\.5"),
    (dict(coeff="pair_coeff * * potentials_missing.eos"), r"cannot open equation-of-state file"),
    (dict(fix="fix h all disph/h 0"), r"NNGB must be > 0, got 0"),
    (dict(fix="fix h all disph/h -3"), r"NNGB must be > 0, got -3"),
    (dict(fix="fix h all disph/h 10"), r"NNGB = 10 is not larger than a particle's own contribution 10\.67"),
    (dict(fix="fix h all disph/h 32 tol"), r"keyword 'tol' needs a value"),
    (dict(fix="fix h all disph/h 32 hmin 5"), r"hmin 5 is not below the smoothing-length limit"),
    (dict(fix="fix h all disph/h 32 foo 1"), r"unknown keyword 'foo'"),
    (dict(pair="pair_style disph dissph"), r"unknown formulation 'dissph'"),
    (dict(pair="pair_style disph disph kernel gauss"), r"unknown kernel 'gauss'"),
    (dict(pair="pair_style disph disph kernel"), r"keyword 'kernel' needs 1 value"),
    (dict(pair="pair_style disph disph kernel wendland2 gradient tc92"), r"tc92 is defined for kernel cubic only"),
    (dict(pair="pair_style disph disph switch foo"), r"unknown switch 'foo'"),
    (dict(pair="pair_style disph disph switch mm97 alpha_min -0.1"), r"switch mm97 alpha_min must be >= 0, got -0.1"),
    (dict(pair="pair_style disph disph switch cd10 alpha_max 0"), r"switch cd10 alpha_max must be > 0, got 0"),
    (dict(pair="pair_style disph disph switch mm97 decay -2"), r"switch mm97 decay must be > 0, got -2"),
    (dict(pair="pair_style disph disph switch cd10 alpha_min 1.5 alpha_max 1"),
     r"switch cd10 alpha_min 1.5 is larger than alpha_max 1"),
    (dict(pair="pair_style disph disph switch cd10 balsara yes"), r"switch cd10 has no keyword 'balsara'"),
    (dict(pair="pair_style disph disph switch mm97 start -1"), r"switch mm97 start must be >= 0, got -1"),
    (dict(pair="pair_style disph disph switch mm97 start 0"),
     r"switch mm97 start 0 is outside \[alpha_min, alpha_max\] = \[0\.1, 1\]"),
    (dict(pair="pair_style disph disph switch cd10 start 3"),
     r"switch cd10 start 3 is outside \[alpha_min, alpha_max\] = \[0, 2\]"),
    (dict(pair="pair_style disph disph switch mm97 balsara maybe"), r"Expected boolean parameter instead of 'maybe'"),
    (dict(pair="pair_style disph disph switch mm97 decay"), r"switch mm97 keyword 'decay' needs a value"),
    (dict(pair="pair_style disph disph switch mm97 alpha_max abc"), r"Expected floating point parameter instead of 'abc'"),
    (dict(pair="pair_style disph disph viscosity -1 3"), r"viscosity ALPHA BETA must be >= 0"),
    (dict(pair="pair_style disph disph bogus"), r"unknown keyword 'bogus'"),
    (dict(pair="pair_style disph disph exponent 0"), r"exponent must be in \(0,1\], got 0"),
    (dict(pair="pair_style disph ssph exponent 0.5"), r"exponent applies to formulation disph only"),
    (dict(fix="", integrate="fix i all sph"), r"requires exactly one fix disph/h"),
    (dict(pair="pair_style sph/idealgas", coeff="pair_coeff * * 1.0 1.5"), r"Fix disph/h requires pair_style disph"),
    (dict(style="atomic", e=""), r"requires atom attributes esph, rho and vest"),
    (dict(e="set type 1 sph/e 0.0"), r"atom 1 has internal energy esph = 0"),
    (dict(e="set type 1 sph/e -1.0"), r"atom 1 has internal energy esph = -1"),
    (dict(mass="0.0"), r"[Mm]ass"),
])
def test_bad_input_is_a_clear_error(changes, message):
    with pytest.raises(Exception, match=message):
        run_script(**changes)


def test_per_type_gamma_needs_matching_types():
    lmp = sphdi.lammps()
    lmp.commands_string(BASE.format(style="sph", mass="1.0").replace("create_box 1", "create_box 2")
                        + "mass 2 1.0\npair_style disph disph\n")
    with pytest.raises(Exception, match=r"I and J must be the same types"):
        lmp.command("pair_coeff 1 2 1.4")
    with pytest.raises(Exception, match=r"Numeric index 3 is out of bounds|out of bounds"):
        lmp.command("pair_coeff 3 3 1.4")
    lmp.command("pair_coeff 1 1 1.4")
    lmp.commands_string("set type 1 sph/e 1.0\nfix h all disph/h 32\nfix i all sph")
    # LAMMPS itself lists the types whose coefficient (gamma) is missing
    with pytest.raises(Exception, match=r"(?s)pair coeffs are not set.*2      2: is not set"):
        lmp.command("run 0 post no")
    lmp.close()


# ---------------------------------------------------------------------------
# More bad input (missing values, out-of-range settings, bad state at
# setup, non-converging h solves); each must stop with a message naming it.
# ---------------------------------------------------------------------------

DT = "fix i all sph\nfix dt all disph/dt {}"


@pytest.mark.parametrize("changes,message", [
    # NNGB against the particle count (64 atoms)
    (dict(fix="fix h all disph/h 100"), r"NNGB = 100 is not smaller than the number of particles 64"),
    (dict(fix="fix h all disph/h 64"), r"NNGB = 64 is not smaller than the number of particles 64"),
    # missing values and arguments
    (dict(fix="fix h all disph/h"), r"Illegal fix disph/h command"),
    (dict(fix="fix h all disph/h 32 hmax"), r"keyword 'hmax' needs a value"),
    (dict(fix="fix h all disph/h 32 maxfail"), r"keyword 'maxfail' needs a value"),
    (dict(pair="pair_style disph disph viscosity 1"), r"keyword 'viscosity' needs 2 value"),
    (dict(pair="pair_style disph disph switch"), r"keyword 'switch' needs 1 value"),
    (dict(pair="pair_style disph disph gradient"), r"keyword 'gradient' needs 1 value"),
    (dict(pair="pair_style disph disph exponent"), r"keyword 'exponent' needs 1 value"),
    (dict(pair="pair_style disph disph conduction 1"), r"keyword 'conduction' needs 2 value"),
    (dict(pair="pair_style disph disph exponent auto"), r"keyword 'exponent auto' needs 2 value"),
    (dict(pair="pair_style disph disph exponent auto 1"), r"exponent auto CONTRAST must be > 1, got 1"),
    (dict(pair="pair_style disph ssph exponent auto 100"), r"exponent applies to formulation disph only"),
    (dict(pair="pair_style disph disph conduction -0.5 price"), r"conduction ALPHA_U must be >= 0, got -0\.5"),
    (dict(pair="pair_style disph ssph conduction 1 wadsley"), r"unknown conduction signal 'wadsley' \(expected price or velocity\)"),
    (dict(coeff="pair_coeff * *"), r"expected 'pair_coeff I J GAMMA\|FILE', got 2 args"),
    (dict(coeff="pair_coeff * * 1.4 1.4"), r"expected 'pair_coeff I J GAMMA\|FILE', got 4 args"),
    (dict(integrate=DT.format("")), r"Illegal fix disph/dt command"),
    (dict(integrate=DT.format("0.3 dtmax")), r"keyword 'dtmax' needs a value"),
    (dict(integrate=DT.format("0.3 tend")), r"keyword 'tend' needs a value"),
    (dict(integrate=DT.format("0.3 tend abc")), r"Expected floating point parameter instead of 'abc'"),
    (dict(integrate=DT.format("0.3 tend inf")), r"Expected floating point parameter instead of 'inf'"),
    # unknown names
    (dict(pair="pair_style disph disph gradient foo"), r"unknown gradient 'foo'"),
    (dict(integrate=DT.format("0.3 foo 1")), r"Fix disph/dt: unknown keyword 'foo'"),
    # values that are not numbers, or not finite
    (dict(fix="fix h all disph/h abc"), r"Expected floating point parameter instead of 'abc'"),
    (dict(fix="fix h all disph/h nan"), r"Expected floating point parameter instead of 'nan'"),
    (dict(fix="fix h all disph/h 32 tol inf"), r"Expected floating point parameter instead of 'inf'"),
    (dict(integrate=DT.format("nan")), r"Expected floating point parameter instead of 'nan'"),
    (dict(coeff="pair_coeff * * inf"), r"cannot open equation-of-state file inf"),
    # out-of-range settings
    (dict(fix="fix h all disph/h 32 tol 0"), r"tol must be in \(0,1\), got 0"),
    (dict(fix="fix h all disph/h 32 tol 1"), r"tol must be in \(0,1\), got 1"),
    (dict(fix="fix h all disph/h 32 maxfail 1.5"), r"maxfail must be in \[0,1\], got 1.5"),
    (dict(fix="fix h all disph/h 32 maxiter 0"), r"maxiter must be >= 1, got 0"),
    (dict(fix="fix h all disph/h 32 hgrow 0.5"), r"hgrow must be >= 1, got 0.5"),
    (dict(fix="fix h all disph/h 32 hmax 0"), r"hmax must be > 0, got 0"),
    # the 4 x 4 x 4 periodic box: a support 2 hmax above twice its length is refused
    (dict(fix="fix h all disph/h 32 hmax 10"),
     r"hmax 10 gives a neighbor cutoff 20 larger than twice the periodic box length 4; lower hmax"),
    (dict(fix="fix h all disph/h 32 hmin -1"), r"hmin must be >= 0, got -1"),
    (dict(fix="fix h all disph/h 32 hmin 1 hmax 0.5"), r"hmin 1 must be smaller than hmax 0.5"),
    (dict(fix="fix h all disph/h 32 hmax 0.1"),
     r"64 particles need a smoothing length above the limit 0.1 at step 0 \(the largest about "
     r"[\d.]+\); give hmax >= [\d.]+, or overflow clamp"),
    (dict(fix="fix h all disph/h 32 overflow stop"), r"overflow must be error or clamp, got stop"),
    (dict(fix="fix h all disph/h 32 overflow"), r"keyword 'overflow' needs a value"),
    (dict(fix="fix h all disph/h 32 kappamax 1"), r"kappamax must be > 1, got 1"),
    (dict(fix="fix h all disph/h 32 kappamax -5"), r"kappamax must be > 1, got -5"),
    (dict(fix="fix h all disph/h 32 kappamax"), r"keyword 'kappamax' needs a value"),
    (dict(fix="fix h all disph/h 32 rows some"), r"Fix disph/h: rows must be needed or all, got some"),
    (dict(integrate=DT.format("0")), r"CFL must be in \(0,1\], got 0"),
    (dict(integrate=DT.format("1.5")), r"CFL must be in \(0,1\], got 1.5"),
    (dict(integrate=DT.format("0.3 dtmin -1")), r"dtmin must be >= 0, got -1"),
    (dict(integrate=DT.format("0.3 dtmax 0")), r"dtmax must be > 0, got 0"),
    (dict(integrate=DT.format("0.3 dtmin 1 dtmax 0.1")), r"dtmin 1 is larger than dtmax 0.1"),
    (dict(pair="pair_style disph disph exponent 1.5"), r"exponent must be in \(0,1\], got 1.5"),
    # group, number of fixes, which styles go together
    (dict(fix="group half id 1:32\nfix h half disph/h 32"),
     r"type 1 has a pair disph coefficient .*but 32 of its atoms are not in group half of fix h"),
    (dict(fix="fix h all disph/h 32\nfix h2 all disph/h 32"), r"requires exactly one fix disph/h.*found 2"),
    (dict(fix="", integrate=DT.format("0.3")), r"requires exactly one fix disph/h.*found 0"),
    (dict(style="atomic", e="", pair="pair_style disph disph", fix="", integrate=""),
     r"Pair style disph requires atom attributes esph, rho and vest"),
])
def test_more_bad_input_is_a_clear_error(changes, message):
    with pytest.raises(Exception, match=message):
        run_script(**changes)


def _lammps_with_state(log=None):
    """The good system, set up but not run (the test then spoils one atom)."""
    lmp = sphdi.lammps(cmdargs=["-log", log or "none", "-nocite", "-screen", "none"])
    p = GOOD
    lmp.commands_string(BASE.format(style="sph", mass="1.0") + "\n".join(
        [p["e"], p["pair"], p["coeff"], p["fix"], p["integrate"]]))
    return lmp


@pytest.mark.parametrize("array,column,value,message", [
    ("v", 2, float("nan"), r"atom 5 has a non-finite position or velocity at step 0"),
    ("v", 0, float("-inf"), r"atom 5 has a non-finite position or velocity at step 0"),
    ("esph", None, float("nan"), r"atom 5 has internal energy esph = nan .* at step 0"),
    ("esph", None, float("inf"), r"atom 5 has internal energy esph = inf .* at step 0"),
    ("esph", None, -1.0, r"atom 5 has internal energy esph = -1 .* at step 0"),
    # positions: fix disph/h checks before LAMMPS' own check (domain->pbc), which names no atom
    ("x", 0, float("nan"), r"atom 5 has a non-finite position or velocity at step 0"),
    ("x", 1, float("inf"), r"atom 5 has a non-finite position or velocity at step 0"),
])
def test_non_finite_state_at_setup_names_the_atom(array, column, value, message):
    import numpy as np

    lmp = _lammps_with_state()
    try:
        i = int(np.where(lmp.numpy.extract_atom("id") == 5)[0][0])
        data = lmp.numpy.extract_atom(array)
        if column is None:
            data[i] = value
        else:
            data[i, column] = value
        with pytest.raises(Exception, match=message):
            lmp.command("run 0 post no")
    finally:
        lmp.close()


def test_non_finite_position_names_the_atom():
    import numpy as np

    lmp = _lammps_with_state()
    try:
        i = int(np.where(lmp.numpy.extract_atom("id") == 5)[0][0])
        lmp.numpy.extract_atom("x")[i, 0] = float("nan")
        with pytest.raises(Exception, match=r"atom 5 has a non-finite position"):
            lmp.command("run 0 post no")
    finally:
        lmp.close()


def test_h_solver_failures_beyond_maxfail_stop_the_run():
    with pytest.raises(Exception, match=r"64 of 64 smoothing-length solves did not converge within "
                                        r"maxiter = 1 at step 0 \(more than maxfail = 0.01 of them\)"):
        run_script(fix="fix h all disph/h 32 maxiter 1")


def test_h_solver_failures_below_maxfail_are_a_counted_warning(tmp_path):
    log = str(tmp_path / "log.lammps")
    lmp = sphdi.lammps(cmdargs=["-log", log, "-nocite", "-screen", "none"])
    p = dict(GOOD, fix="fix h all disph/h 32 maxiter 1 maxfail 1")
    try:
        lmp.commands_string(BASE.format(style="sph", mass="1.0") + "\n".join(
            [p["e"], p["pair"], p["coeff"], p["fix"], p["integrate"], "run 3"]))
        failed = lmp.extract_fix("h", 0, 1, 1)   # vector element 2: failed solves of the run
    finally:
        lmp.close()
    text = open(log).read()
    assert "WARNING: Fix disph/h: 64 particles did not converge within maxiter = 1 at step 0" in text
    assert "particle smoothing-length solves did not converge in this run" in text
    assert failed >= 64


def test_time_step_far_above_the_cfl_limit_warns(tmp_path):
    log = str(tmp_path / "log.lammps")
    lmp = sphdi.lammps(cmdargs=["-log", log, "-nocite", "-screen", "none"])
    p = dict(GOOD, integrate="fix i all sph\ntimestep 10.0")
    try:
        lmp.commands_string(BASE.format(style="sph", mass="1.0") + "\n".join(
            [p["e"], p["pair"], p["coeff"], p["fix"], p["integrate"], "run 0 post no"]))
    finally:
        lmp.close()
    assert re.search(r"WARNING: Fix disph/h: the time step 10 is [\d.]+ times the Courant limit",
                     open(log).read())


def test_neighbor_checks_less_often_than_every_step_warn(tmp_path):
    """The ghost atoms are valid while no atom moved half the skin: LAMMPS must
    check that every step (neigh_modify every 1 delay 0), else a warning."""
    log = str(tmp_path / "log.lammps")
    lmp = sphdi.lammps(cmdargs=["-log", log, "-nocite", "-screen", "none"])
    p = dict(GOOD, integrate="fix i all sph\nneigh_modify every 2 delay 4")
    try:
        lmp.commands_string(BASE.format(style="sph", mass="1.0") + "\n".join(
            [p["e"], p["pair"], p["coeff"], p["fix"], p["integrate"], "run 0 post no"]))
    finally:
        lmp.close()
    assert ("WARNING: Fix disph/h: neigh_modify every 2 delay 4: the ghost atoms are renewed "
            "only when LAMMPS reneighbors") in open(log).read()


def test_empty_type_range_is_a_clear_error(tmp_path):
    import subprocess

    script = BASE.format(style="sph", mass="1.0") + "\n".join(
        [GOOD["e"], GOOD["pair"], "pair_coeff '' * 1.4", GOOD["fix"], GOOD["integrate"], "run 0 post no"])
    (tmp_path / "in.empty").write_text(script)
    proc = subprocess.run([sphdi.lmp_executable(), "-in", "in.empty", "-log", "none", "-nocite"],
                          cwd=tmp_path, capture_output=True, text=True, timeout=60)
    assert "ERROR: Pair coeff for disph: empty atom type range" in proc.stdout + proc.stderr


# ---------------------------------------------------------------------------
# The time integration of the internal energy: a run whose atoms no fix
# integrates esph (fix nve in place of fix sph) keeps the thermal energy frozen
# while the pressure forces do work; it must stop. Two integrators of the same
# atoms are legal but suspect: one warning.
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("changes,message", [
    (dict(integrate="fix i all nve"),
     r"64 of 64 atoms are in no fix that integrates the internal energy esph \(fix sph, "
     r"fix sph/stationary, fix disph/kdk, fix disph/cosmo; this run has: fix i nve\).*use fix sph"),
    (dict(integrate=""), r"64 of 64 atoms are in no fix that integrates .*this run has: none"),
    (dict(integrate="group low id 1:16\nfix i low sph"), r"48 of 64 atoms are in no fix"),
    (dict(pair="pair_style disph disph energy fixed", integrate="fix i all nve"),
     r"64 of 64 atoms are in no fix that integrates"),
    (dict(pair="pair_style disph disph energy"), r"keyword 'energy' needs 1 value"),
    (dict(pair="pair_style disph disph energy frozen"), r"unknown energy 'frozen' \(expected integrate or fixed\)"),
])
def test_run_without_an_energy_integrator_is_a_clear_error(changes, message):
    with pytest.raises(Exception, match=message):
        run_script(**changes)


def test_particles_held_in_place_may_use_fix_sph_stationary():
    run_script(integrate="group wall id 1:16\ngroup gas id 17:64\nfix i gas sph\nfix w wall sph/stationary")


def _run_log(tmp_path, integrate, pair=GOOD["pair"], runs=("run 0 post no",)):
    log = str(tmp_path / "log.lammps")
    lmp = sphdi.lammps(cmdargs=["-log", log, "-nocite", "-screen", "none"])
    try:
        lmp.commands_string(BASE.format(style="sph", mass="1.0") + "\n".join(
            [GOOD["e"], "velocity all create 0.1 4928", pair, GOOD["coeff"], GOOD["fix"], integrate,
             "compute e all sph/e/atom", "compute eth all reduce sum c_e", "thermo_style custom step c_eth",
             "thermo_modify format float %.17g"] + list(runs)))
    finally:
        lmp.close()
    return open(log).read()


@pytest.mark.parametrize("integrate,message", [
    ("fix i all sph\nfix n all nve",
     "64 atoms are time integrated by more than one fix (fix i sph, fix n nve): their positions and "
     "velocities advance more than once per step"),
    ("fix i all sph\nfix s all sph/stationary",
     "64 atoms have their internal energy esph integrated by more than one fix (fix i sph, "
     "fix s sph/stationary): esph advances more than once per step"),
])
def test_double_integration_warns_once(tmp_path, integrate, message):
    text = _run_log(tmp_path, integrate, runs=("run 2", "run 2"))
    assert text.count("WARNING: Pair style disph: " + message) == 1, text


def _thermal_energy(text):
    return [float(line.split()[1]) for line in text.splitlines()
            if re.fullmatch(r"\s*\d+\s+\S+\s*", line)]


def test_energy_fixed_holds_esph_while_the_gas_moves(tmp_path):
    """energy fixed: fix sph moves the particles but esph stays as it was (the
    isothermal relaxation of a glass); without it the same run changes esph."""
    fixed = _thermal_energy(_run_log(tmp_path, "fix i all sph\ntimestep 0.01",
                                     pair="pair_style disph disph energy fixed", runs=("run 20",)))
    free = _thermal_energy(_run_log(tmp_path, "fix i all sph\ntimestep 0.01", runs=("run 20",)))
    assert len(fixed) == 2 and fixed[0] == fixed[-1]
    assert abs(free[-1] - free[0]) > 1e-6
