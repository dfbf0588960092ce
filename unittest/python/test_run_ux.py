"""The Python driver as a user meets it: the progress bar and the warnings of a
run, ``python -m sphdi run``, a gamma per particle type, gravity added to
run.run, and the plots and metrics of a user's own snapshots."""
import os
import re
import subprocess
import sys

import numpy as np
import pytest

from sphdi import analysis, gravity, lammps_data, plots, run, scenes


def uniform_2d(n=8):
    """A 2-D gas at rest on a square lattice (every particle sees the same
    neighbors: forces and pressure differences vanish to round-off)."""
    return scenes.uniform(n=n, dimension=2, lattice_kind="cubic")


def test_progress_bar_reaches_the_end_time(tmp_path, capsys):
    res = run.run(uniform_2d(), "disph", [0.05, 0.1], str(tmp_path / "on"), options=run.Options(progress=True))
    shown = re.findall(r"t = ([0-9.e+-]+)/([0-9.e+-]+)", capsys.readouterr().err)
    assert shown, "no progress bar on stderr"
    assert float(shown[-1][0]) == float(shown[-1][1]) == 0.1        # the bar's last state: t_end of t_end
    assert res.thermo["time"][-1] == pytest.approx(0.1, rel=1e-12)   # what the bar read: the log's time
    run.run(uniform_2d(), "disph", [0.1], str(tmp_path / "off"), options=run.Options(progress=False))
    assert "t = " not in capsys.readouterr().err


def test_a_run_of_a_fixed_number_of_steps_with_extra_thermo_columns(tmp_path):
    """Options(steps=7) ends the run after 7 steps, before its last output time;
    the extra thermo columns (fix disph/h's timers, as the bench reads them) follow
    the usual ones, which parse_thermo still reads."""
    res = run.run(uniform_2d(), "disph", [10.0], str(tmp_path),
                  options=run.Options(steps=7, thermo_every=1, extra_thermo="f_h[8] f_h[9]", progress=False))
    assert res.steps == 7 and res.thermo["time"][-1] < 10.0
    assert list(res.thermo) == run.THERMO_NAMES
    with open(os.path.join(str(tmp_path), "log.lammps")) as fh:
        header = [line.split() for line in fh if line.startswith("   Step")]
    assert header[-1][-2:] == ["f_h[8]", "f_h[9]"]


def test_a_finished_run_is_read_back_from_the_cache_not_rerun(tmp_path):
    """run.run with a RunCache: the same scene and input in the same directory is
    the earlier run read back (its snapshots and wall time, no new log); another
    input, or the same one without a cache, runs again; a run directory whose
    dumps are gone runs again too."""
    workdir, cache, times = str(tmp_path), run.RunCache(), [0.05]
    log = os.path.join(workdir, "log.lammps")
    first = run.run(uniform_2d(), "disph", times, workdir, options=run.Options(progress=False), cache=cache)
    stamp = os.stat(log).st_mtime_ns
    again = run.run(uniform_2d(), "disph", times, workdir, options=run.Options(progress=False), cache=cache)
    assert os.stat(log).st_mtime_ns == stamp and again.wall == first.wall
    np.testing.assert_array_equal(again.snapshots[-1]["x"], first.snapshots[-1]["x"])
    for name in os.listdir(workdir):
        if name.startswith("dump.t."):
            os.remove(os.path.join(workdir, name))
    rerun = run.run(uniform_2d(), "disph", times, workdir, options=run.Options(progress=False), cache=cache)
    assert os.stat(log).st_mtime_ns != stamp and len(rerun.snapshots) == 2
    stamp = os.stat(log).st_mtime_ns
    run.run(uniform_2d(), "disph", times, workdir, options=run.Options(cfl=0.2, progress=False), cache=cache)
    assert os.stat(log).st_mtime_ns != stamp


def test_a_forced_courant_warning_is_reported_once_with_its_count(tmp_path, capsys):
    """cflcheck 0.01: every step of every run is above 0.01 times the Courant
    limit; fix disph/h warns at the first step of each of the 3 runs (the same
    warning, at other steps) and sums up each run: printed once each, counted 3."""
    workdir = str(tmp_path)
    scene = uniform_2d()
    lammps_data.write_data(os.path.join(workdir, "scene.data"), scene)
    options = run.Options(extra_fix_h="cflcheck 0.01")
    with open(os.path.join(workdir, "in.runs"), "w") as fh:
        fh.write(run.input_script(scene, "disph", [], "scene.data", options) + "run 5\n" * 3)
    run.execute("in.runs", workdir)
    printed = capsys.readouterr().err.splitlines()
    with open(os.path.join(workdir, "log.lammps")) as fh:
        warnings = run.log_warnings(fh.read())
    first = [w for w in warnings if "times the Courant limit" in w and "at step" in w]
    summary = [w for w in warnings if "exceeded cflcheck times the Courant limit" in w]
    assert len(first) == 1 and warnings[first[0]] == 3
    assert len(summary) == 1 and warnings[summary[0]] == 3 and "on 5 steps" in summary[0]
    assert [line for line in printed if "at step" in line] == [f"LAMMPS {first[0]}  [3 times]"]
    # run.run keeps them in its Result: one run of 4 steps
    res = run.run(scene, "disph", [0.1], str(tmp_path / "run"), options=options)
    kept = {w: c for w, c in res.warnings.items() if "Courant limit" in w}
    assert list(kept.values()) == [1, 1]
    assert any(f"on {res.steps} steps" in w for w in kept)


def test_python_m_sphdi_run_a_scene_then_its_input_script(tmp_path):
    out = tmp_path / "uniform"
    cmd = [sys.executable, "-m", "sphdi", "run", "uniform", "--n", "8", "--dimension", "2", "--lattice", "cubic",
           "--t", "0.05", "0.1", "--out", str(out), "--no-progress"]
    done = subprocess.run(cmd, capture_output=True, text=True, check=True)
    assert "uniform disph: 64 particles" in done.stdout
    assert {"scene.data", "in.run", "log.lammps", "dump.t.0.bin"} <= set(os.listdir(out))
    dumps = [lammps_data.read_dump(out / name)[0] for name in os.listdir(out) if name.startswith("dump.t.")]
    assert sorted(round(d["time"], 12) for d in dumps) == [0.0, 0.05, 0.1]
    for d in dumps:   # a gas at rest in pressure equilibrium stays at rest
        assert np.abs(np.c_[d["vx"], d["vy"]]).max() < 1e-12
    with open(out / "log.lammps") as fh:
        first = run.parse_thermo(fh.read())
    # the input script it wrote, run by hand: the same run, row by row
    subprocess.run([sys.executable, "-m", "sphdi", "run", str(out / "in.run"), "--t-end", "0.1"],
                   capture_output=True, text=True, check=True)
    with open(out / "log.lammps") as fh:
        again = run.parse_thermo(fh.read())
    for name in first:
        np.testing.assert_array_equal(again[name], first[name])


@pytest.mark.parametrize("scheme", ["disph", "ssph"])
def test_two_gases_each_with_its_own_gamma(tmp_path, scheme):
    """Left half gamma 1.4, right half 5/3, the same pressure P0 and density:
    u_t = P0 / ((gamma_t - 1) rho).  LAMMPS' pressure (compute disph/atom) of
    every particle is (gamma_t - 1) rho u of its own type, and uniform."""
    scene = scenes.uniform(n=16, dimension=2, lattice_kind="cubic", gamma=1.4)
    right = scene.x[:, 0] >= 0.5
    scene.type = np.where(right, 2, 1)
    scene.type_gamma = {2: 5.0 / 3.0}
    p0 = scene.meta.get("pressure", 1.0)
    scene.u = p0 / ((scene.gammas - 1.0) * scene.rho)
    np.testing.assert_allclose(scene.pressure, p0, rtol=1e-14)
    res = run.run(scene, scheme, [0.05], str(tmp_path), options=run.Options(extra_columns="c_st[3]"))
    with open(tmp_path / "in.run") as fh:
        text = fh.read()
    assert "pair_coeff * * 1.4\npair_coeff 2 2 1.6666666666666667\n" in text
    for snap in res.snapshots:
        mass = scene.mass[0]
        gamma = np.where(snap["type"] == 2, 5.0 / 3.0, 1.4)
        np.testing.assert_allclose(snap["c_st[3]"], (gamma - 1.0) * snap["c_rho"] * snap["c_e"] / mass,
                                   rtol=1e-9)   # the dump's 10 digits
        np.testing.assert_allclose(run.pressure(snap, scene), snap["c_st[3]"], rtol=1e-9)
        p = snap["c_st[3]"]
        assert np.ptp(p) / p.mean() < 1e-9, "a pressure step at the contact of the two gases"


def test_run_with_gravity_gives_the_forces_of_the_gravity_driver(tmp_path):
    """The same particles through run.run(options.gravity) and through the
    Evrard input of sphdi.gravity (pair grav/cut over every pair): the same
    forces on every particle to round-off.  The smoothing lengths are solved to
    1e-12 in both (fix disph/h's default tolerance 1e-4 would leave differences
    of that order between two neighbor-list orders)."""
    scene = scenes.evrard(300)
    soft, tight = 0.1, "hmax 8.0 tol 1e-12"
    options = run.Options(nngb=50, viscosity=(1.0, 2.0), switch="balsara", extra_fix_h=tight,
                          extra_columns="fx fy fz", gravity=gravity.Gravity(soft, style="cut"))
    res = run.run(scene, "disph", [], str(tmp_path / "run"), options=options)
    full = "write_dump all custom forces id fx fy fz modify format float %.17g\n"
    with open(tmp_path / "run" / "in.run") as fh:
        script = fh.read()
    with open(tmp_path / "run" / "in.full", "w") as fh:   # the run's own input, forces in 17 digits
        fh.write(script + full)
    run.execute("in.full", str(tmp_path / "run"))
    ours = lammps_data.read_dump(tmp_path / "run" / "forces")[0]
    ref_dir = tmp_path / "driver"
    ref_dir.mkdir()
    lammps_data.write_data(str(ref_dir / "evrard.data"), scene, atom_style="hybrid sph charge")
    ref_script = gravity.evrard_input("disph", softening=soft, n=scene.n, t_end=0.0, gravity="direct")
    with open(ref_dir / "in.evrard", "w") as fh:
        fh.write(ref_script + f"fix h all disph/h 50 {tight}\nrun 0\n" + full)
    run.execute("in.evrard", str(ref_dir))
    ref = lammps_data.read_dump(ref_dir / "forces")[0]
    f_ours = np.c_[ours["fx"], ours["fy"], ours["fz"]]
    f_ref = np.c_[ref["fx"], ref["fy"], ref["fz"]]
    scale = np.abs(f_ref).max()
    assert scale > 0
    assert np.abs(f_ours - f_ref).max() < 1e-12 * scale
    # the Result's own snapshot (10-digit dump) carries them
    np.testing.assert_allclose(res.snapshots[0]["fx"], ref["fx"], rtol=1e-9, atol=1e-9 * scale)


def test_run_with_pppm_gravity_is_the_ewald_sum(tmp_path):
    """run.run with grav/long + PPPM in a periodic box of cold gas (u = 1e-12:
    pressure forces 1e-12 of gravity): the forces and the potential energy in
    the run's total energy are those of the Ewald sum, to PPPM's accuracy."""
    box = 6.0
    rng = np.random.default_rng(3)
    n = 300
    x = rng.uniform(0, box, (n, 3))
    scene = scenes.Scene(x, np.zeros_like(x), np.ones(n), np.full(n, 1e-12), np.full(n, n / box**3),
                         np.ones(n, int), ((0.0, box),) * 3, 3, (True, True, True), gravity.GAMMA,
                         {"name": "cold box"})
    field = gravity.Gravity(0.5, style="long", cutoff=2.0, kspace="pppm", accuracy=1e-6)
    res = run.run(scene, "disph", [], str(tmp_path), options=run.Options(extra_columns="fx fy fz", gravity=field))
    with open(tmp_path / "in.run") as fh:
        text = fh.read()
    assert "atom_style hybrid sph charge" in text and "kspace_style pppm 1e-06" in text
    f_ref, e_ref = gravity.ewald_gravity(x, scene.mass, [box] * 3, 1.0, 0.5)
    snap = res.snapshots[0]
    f = np.c_[snap["fx"], snap["fy"], snap["fz"]]
    rms = np.sqrt(((f - f_ref) ** 2).sum(1).mean() / (f_ref**2).sum(1).mean())
    assert rms < 1e-5
    assert res.thermo["etotal"][0] == pytest.approx(e_ref, rel=1e-5)


def test_sod_profiles_and_metrics_of_a_users_snapshot(tmp_path):
    """A user's snapshot that is the exact solution at t = 0.15 has L1 errors of
    interpolation size; adding 0.01 to its density adds 0.01 to L1(rho).  Arrays,
    a Snapshot object and a dump-like dict give the same numbers."""
    scene = scenes.sod(n_left=16, dimension=2, lattice_kind="cubic")
    t = 0.15
    x = scene.x[:, 0]
    exact = analysis.sod_tube_exact(x, t, scene.meta)
    arrays = dict(x=x, y=scene.x[:, 1], rho=exact["rho"], P=exact["p"], vx=exact["u"], time=t)
    out = plots.sod_profiles(arrays, tmp_path / "exact.png", scene=scene)
    assert os.path.exists(out["path"])
    col = out["columns"][0]
    assert col["t"] == t
    assert col["l1_rho"] < 1e-3 and col["l1_p"] < 1e-3 and col["l1_vx"] < 1e-3
    # the bins of the undisturbed dense gas hold its exact density
    rarefaction_head = exact["x_head_l"]
    undisturbed = col["binned"]["x"] < rarefaction_head - 1.0 / 16
    np.testing.assert_allclose(col["binned"]["rho"][undisturbed], scene.meta["left"]["rho"], rtol=1e-14)
    shifted = dict(arrays, rho=exact["rho"] + 0.01)
    snap_obj = analysis.snapshot(shifted)
    both = plots.sod_profiles({"arrays": shifted, "object": snap_obj}, tmp_path / "shifted.png", scene=scene)
    a, b = both["columns"]
    assert a["l1_rho"] == pytest.approx(col["l1_rho"] + 0.01, abs=1e-3)
    for key in ("l1_rho", "l1_p", "l1_vx", "blip"):
        assert a[key] == b[key]
    np.testing.assert_array_equal(a["binned"]["rho"], b["binned"]["rho"])
    # a dump-like dict (c_rho, c_e = m u): the pressure comes from the scene's gamma
    dump_like = dict(x=x, y=scene.x[:, 1], vx=exact["u"], type=scene.type, c_rho=exact["rho"],
                     c_e=scene.mass * exact["e"])
    m = analysis.sod_metrics(scene, dump_like, t)
    assert m["l1_p"] == pytest.approx(col["l1_p"], abs=1e-12)


def test_density_maps_of_a_users_snapshots(tmp_path):
    scene = scenes.uniform(n=8, dimension=2, lattice_kind="cubic")
    rho = 1.0 + 0.5 * np.sin(2 * np.pi * scene.x[:, 0])
    snaps = [dict(x=scene.x, rho=rho, time=0.0), analysis.Snapshot(scene.x, scene.v, 2 * rho, None, None,
                                                                    scene.type, scene.mass, time=1.0)]
    out = plots.density_maps(snaps, tmp_path / "maps.png", "mine", scene=scene)
    assert os.path.exists(out["path"])
    assert [p["t"] for p in out["panels"]] == [0.0, 1.0]
    for panel, factor in zip(out["panels"], (1, 2)):
        np.testing.assert_array_equal(panel["x"], scene.x[:, 0])   # 2-D: every particle drawn
        np.testing.assert_array_equal(panel["rho"], factor * rho)
    # a snapshot of a run of the same scene (read_dump dict): its density by name
    res = run.run(scene, "disph", [0.05], str(tmp_path / "run"))
    out = plots.density_maps({"disph": res.snapshots}, tmp_path / "run.png", "run", scene=scene)
    np.testing.assert_array_equal(out["panels"][-1]["rho"], res.snapshots[-1]["c_rho"])


def every_option(parser):
    import argparse

    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                for option, text in every_option(sub):
                    yield f"{name} {option}", text
        elif not isinstance(action, argparse._HelpAction):
            yield "/".join(action.option_strings) or action.dest, action.help


def test_every_command_line_option_has_a_help_text():
    from sphdi.__main__ import build_parser

    options = list(every_option(build_parser())) + list(every_option(gravity.parser()))
    assert len(options) > 40
    assert [name for name, text in options if not text] == []
    assert {"run", "gravity", "extremes"} <= set(build_parser()._subparsers._group_actions[0].choices)


@pytest.mark.parametrize("dt,t_end", [(0.1, 0.3), (0.013, 0.2), (1 / 3, 1.0), (0.016095898, 0.2), (0.5, 0.1)])
def test_idealgas_step_count_is_the_step_fix_halt_stopped_on(dt, t_end):
    """sph/idealgas runs steps_to(t_end, dt) steps: the first step count whose
    time, as LAMMPS sums it (n dt), reaches t_end (1 - 1e-12), the step on which
    fix halt v_t >= t_end (1 - 1e-12) stopped the run."""
    n = run.steps_to(t_end, dt)
    threshold = t_end * (1 - 1e-12)
    assert n >= 1 and n * dt >= threshold
    assert n == 1 or (n - 1) * dt < threshold


def test_a_time_bins_run_ends_on_its_last_output_time_in_one_run(tmp_path):
    """Options(integrator=...): fix disph/kdk's tend ends the one run of the input on
    the last output time and prints that step's thermo row (no run 0 after it): the
    row is at t_end, at the step of the last snapshot, and its kinetic and thermal
    energies are those of that snapshot (to the 8 digits of the row)."""
    scene = scenes.sedov(n=12, dimension=2, lattice_kind="hex", seed=1)
    res = run.run(scene, "ssph", [0.01, 0.02], str(tmp_path),
                  options=run.Options(integrator="bins 4 limiter 2", progress=False))
    text = (tmp_path / "in.run").read_text()
    log = (tmp_path / "log.lammps").read_text()
    assert [line for line in text.splitlines() if line.startswith("run ")] == ["run 100000000"]
    assert log.count("Loop time") == 1
    assert "reached tend = 0.02" in log
    assert res.thermo["time"][-1] == pytest.approx(0.02, rel=1e-12)
    last = res.snapshots[-1]
    assert last["time"] == pytest.approx(0.02, rel=1e-12) and last["file"] == run.TIME_DUMPS.replace("*", str(res.steps))
    ke = 0.5 * np.sum(scene.mass * (last["vx"] ** 2 + last["vy"] ** 2))
    assert res.thermo["ke"][-1] == pytest.approx(ke, rel=1e-7)
    assert res.thermo["ethermal"][-1] == pytest.approx(np.sum(last["c_e"]), rel=1e-7)


def test_loop_times_sum_the_runs_of_a_log_with_the_cpu_of_all_ranks():
    """run.loop_times: the wall seconds of every "Loop time" line, and the CPU of
    all ranks from LAMMPS' "% CPU use" (the mean over the ranks); None when a run
    printed no summary (post no)."""
    summary = ("Loop time of 2.5 on 2 procs for 10 steps with 100 atoms\n\n"
               "Performance: 1.0 tau/day, 4.0 timesteps/s, 0.4 katom-step/s\n"
               "80.0% CPU use with 2 MPI tasks x 1 OpenMP threads\n\nMPI task timing breakdown:\n")
    second = "Loop time of 0.5 on 2 procs for 0 steps with 100 atoms\n\n50.0% CPU use with 2 MPI tasks x 1 OpenMP threads\n"
    assert run.loop_times(summary + second) == pytest.approx((3.0, 2.5 * 2 * 0.8 + 0.5 * 2 * 0.5), rel=1e-15)
    wall, cpu = run.loop_times(summary + "Loop time of 1.5 on 2 procs for 7 steps with 100 atoms\n\nwrite_dump x\n")
    assert wall == pytest.approx(4.0, rel=1e-15) and cpu is None
