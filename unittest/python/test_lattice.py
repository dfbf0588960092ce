"""Perfect lattices and glasses: fix disph/h warns once when the particles sit on
a perfect lattice (the symmetric SPH forces keep it one), on 1 and 2 MPI ranks
alike, and not for a jittered lattice or a glass; the package's LAMMPS glass
recipe (in.glass) converges to a uniform glass; python -m sphdi glass writes it."""
import re
import shutil
import subprocess
import sys

import numpy as np
import pytest
from scipy.spatial import cKDTree

from mpi_run import lmp_mpi, ranks
from sphdi import lammps_data, scenes

WARNING = re.compile(r"WARNING: Fix disph/h: (\d+)% of the particles sit on a perfect lattice")


def sod_lattices(jitter=""):
    """A 3-D Sod tube the LAMMPS way: two simple cubic lattices (spacing 0.1 and
    0.2, equal masses) side by side in a periodic box, optionally displaced;
    two runs, so the warning is given at the first setup only."""
    return f"""
units lj
dimension 3
boundary p p p
atom_style sph
atom_modify map array
region box block 0 2 0 0.8 0 0.8 units box
create_box 2 box
region left block 0 1 INF INF INF INF units box
region right block 1 2 INF INF INF INF units box
lattice sc 1000 origin 0.5 0.5 0.5
create_atoms 1 region left
lattice sc 125 origin 0.5 0.5 0.5
create_atoms 2 region right
mass * 0.001
set type 1 sph/e 0.0025
set type 1 sph/rho 1.0
set type 2 sph/e 0.0002
set type 2 sph/rho 0.125
{jitter}
pair_style disph disph
pair_coeff * * 1.4
fix h all disph/h 50
fix integrate all sph
timestep 0.0005
neighbor 0.01 bin
run 2 post no
run 2 post no
"""


@pytest.mark.parametrize("nprocs", [1, 2])
def test_perfect_lattice_warns_once(tmp_path, nprocs):
    log = lmp_mpi(nprocs, sod_lattices(), str(tmp_path))
    assert ranks(log) == nprocs
    found = WARNING.findall(log)
    # every particle is in a repeated neighborhood: the bulk of each lattice and
    # each layer parallel to the interfaces (periodic cross-section)
    assert found == ["100"], log[-3000:]
    assert "displace_atoms" in log


@pytest.mark.parametrize("nprocs", [1, 2])
def test_jittered_lattice_does_not_warn(tmp_path, nprocs):
    # 5% of the dense spacing in every coordinate
    log = lmp_mpi(nprocs, sod_lattices("displace_atoms all random 0.005 0.005 0.005 4321 units box"),
                  str(tmp_path))
    assert ranks(log) == nprocs
    assert not WARNING.search(log)


@pytest.fixture(scope="module")
def recipe_glass(tmp_path_factory):
    """The LAMMPS recipe at a small size: 1024 particles in 2-D."""
    d = tmp_path_factory.mktemp("glass")
    shutil.copyfile(scenes.GLASS_SCRIPT, d / "in.glass")
    log = lmp_mpi(1, (d / "in.glass").read_text().replace("variable N index 4096", "variable N index 1024")
                  .replace("variable dim index 3", "variable dim index 2"), str(d))
    return d, log


def test_recipe_relaxes_to_a_converged_glass(recipe_glass):
    d, log = recipe_glass
    scatter, time, converged = scenes.glass_log_values(log)
    assert converged and time < 2000.0
    # from ~0.5 at the random start to a glass: number density uniform to 0.5%
    progress = [float(s) for s in re.findall(r"GLASS_PROGRESS t = \S+ scatter = (\S+)", log)]
    assert progress[0] > 2 * scatter
    assert scatter < 0.005
    # the stated criterion: the last interval improved the scatter by less than tol = 1%
    assert progress[-1] > 0.99 * progress[-2]
    data = lammps_data.read_data(d / "glass.data")
    assert len(data["id"]) == 1024 and np.all(data["x"][:, 2] == 0.0) and np.all(data["v"] == 0.0)
    # no close pairs and no holes (mean spacing 1)
    side = np.sqrt(1024.0)
    dist, _ = cKDTree(data["x"][:, :2], boxsize=side).query(data["x"][:, :2], k=2)
    assert dist[:, 1].min() > 0.6 and dist[:, 1].max() < 1.4


def _setup_on(data_file, dim, extra=""):
    return f"""
units lj
dimension {dim}
boundary p p p
atom_style sph
atom_modify map array
read_data {data_file}
{extra}
pair_style disph disph
pair_coeff * * 1.6666666666666667
fix h all disph/h 20
fix integrate all sph
timestep 0.01
neighbor 0.2 bin
run 0 post no
"""


@pytest.mark.parametrize("nprocs", [1, 2])
def test_glass_and_its_replicas_do_not_warn(recipe_glass, nprocs):
    d, _ = recipe_glass
    # 4 replicas of the periodic glass: each neighborhood repeats 4 times, not a lattice
    for extra in ("", "replicate 2 2 1"):
        log = lmp_mpi(nprocs, _setup_on("glass.data", 2, extra), str(d))
        assert not WARNING.search(log), extra


def test_square_lattice_from_a_data_file_warns(tmp_path):
    scene = scenes.uniform(32, 2, lattice_kind="cubic")
    lammps_data.write_data(tmp_path / "square.data", scene)
    log = lmp_mpi(1, _setup_on("square.data", 2), str(tmp_path))
    assert WARNING.findall(log) == ["100"]


def test_cli_writes_a_glass_data_file(tmp_path, monkeypatch):
    monkeypatch.setenv("SPHDI_CACHE", str(tmp_path / "cache"))
    out = tmp_path / "g.data"
    proc = subprocess.run([sys.executable, "-m", "sphdi", "glass", "--n", "256", "--dimension", "2",
                           "--box", "2", "1", "-o", str(out)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert re.search(r"scatter 0\.00\d+", proc.stdout), proc.stdout
    data = lammps_data.read_data(out)
    assert len(data["id"]) == 256
    (xlo, xhi), (ylo, yhi), _ = data["box"]
    assert (xhi - xlo, yhi - ylo) == pytest.approx((2.0, 1.0))
    # mass for density 1 in that box; positions inside it
    assert data["masses"][1] == pytest.approx(2.0 / 256)
    assert np.all((data["x"][:, 0] >= xlo) & (data["x"][:, 0] < xhi))
    log = lmp_mpi(1, _setup_on("g.data", 2), str(tmp_path))
    assert not WARNING.search(log)


def test_sod_star_state_metrics_of_the_exact_solution():
    """The driver's metrics measure what they say: zero on the exact solution
    sampled at the particles, +25% where the dense star state is 25% too dense."""
    from sphdi import analysis

    scene = scenes.sod(n_left=24, dimension=3, lattice_kind="cubic", jitter=0.05)
    t = 0.2
    exact = analysis.sod_tube_exact(scene.x[:, 0], t, scene.meta)
    mass = scene.mass[0]
    snap = {"x": scene.x[:, 0], "vx": exact["u"], "c_rho": exact["rho"], "type": scene.type,
            "c_e": mass * exact["p"] / ((scene.gamma - 1.0) * exact["rho"])}
    m = analysis.sod_metrics(scene, snap, t)
    assert m["star_density"] / m["rho_star"] - 1 == pytest.approx(0.0, abs=1e-12)
    assert m["contact_step"] == pytest.approx(0.0, abs=1e-12)
    folded = analysis.sod_tube_exact(np.abs(scene.x[:, 0]), t, scene.meta)
    star_l = (np.abs(scene.x[:, 0]) > folded["x_tail_l"]) & (np.abs(scene.x[:, 0]) < folded["x_contact"])
    snap["c_rho"] = np.where(star_l, 1.25 * exact["rho"], exact["rho"])   # same u: P 25% higher too
    m = analysis.sod_metrics(scene, snap, t)
    assert m["star_density"] / m["rho_star"] - 1 == pytest.approx(0.25, rel=1e-12)
    assert m["contact_step"] == pytest.approx(-0.25, rel=1e-12)


def test_sod_tube_from_lattices_is_wrong_a_glass_is_right(tmp_path):
    """Two perfect simple cubic lattices leave the dense star state far too dense
    with a large pressure step at the contact; a glass removes both, 5% of random
    displacement most of it (doc/validation.md: at n_left = 32 and 64 the lattice
    gives +24% / +26%, the jittered lattice +9% / 0%, the glass -1%)."""
    from sphdi import validate

    records = {r.start: r for r in validate.sod_starts([32], schemes=("disph",), out=str(tmp_path),
                                                          log=lambda *a: None)}
    error = {}
    for start, r in records.items():
        error[start] = r.star_density / r.rho_star - 1
        print(start, f"star density {error[start]:+.3f}", f"P step {r.contact_step:+.3f}", f"blip {r.blip:.3f}")
    assert error["lattice"] > 0.15 and records["lattice"].contact_step < -0.4
    assert abs(error["glass"]) < 0.05 and abs(records["glass"].contact_step) < 0.1
    assert abs(error["jittered lattice"]) < 0.5 * error["lattice"]
    assert abs(records["jittered lattice"].contact_step) < 0.5 * abs(records["lattice"].contact_step)
    # fix disph/h warned for the perfect lattices only
    for start, warned in (("lattice", True), ("jittered_lattice", False), ("glass", False)):
        log = next((tmp_path / start / "runs").glob("sod3d_n32_disph")) / "log.lammps"
        assert bool(WARNING.search(log.read_text())) == warned, start


def test_two_glasses_make_a_sod_tube(tmp_path):
    """The recipe of doc/glass.md at n_left = 32: one glass per region, put side
    by side with read_data add append (2 MPI ranks); away from the interfaces
    each region has its density, uniform to 1%, and there is no lattice warning."""
    shutil.copyfile(scenes.GLASS_SCRIPT, tmp_path / "in.glass")
    for n, out, seed in ((1152, "dense.data", 1), (144, "sparse.data", 2)):
        script = (tmp_path / "in.glass").read_text()
        for var, value in (("N", n), ("Lx", 1), ("Ly", 0.1875), ("Lz", 0.1875), ("out", out), ("seed", seed)):
            script = re.sub(rf"^variable {var} index .*$", f"variable {var} index {value}", script, flags=re.M)
        log = lmp_mpi(1, script, str(tmp_path))
        assert scenes.glass_log_values(log)[2], out
    log = lmp_mpi(2, """
units         lj
atom_style    sph
atom_modify   map array
read_data     dense.data extra/atom/types 1
change_box    all x final 0 2 units box
read_data     sparse.data add append offset 1 0 0 0 0 shift 1 0 0
mass          * $(1.0/(32^3))
set           type 1 sph/rho 1.0
set           type 1 sph/e $(1.0/0.4*mass[1]/1.0)
set           type 2 sph/rho 0.125
set           type 2 sph/e $(0.1/0.4*mass[1]/0.125)
pair_style    disph disph
pair_coeff    * * 1.4
fix           h all disph/h 50
fix           integrate all sph
compute       rho all sph/rho/atom
neighbor      0.01 bin
run           0 post no
write_dump    all custom tube.dump id type x c_rho modify sort id format float %.10g
""", str(tmp_path))
    assert not WARNING.search(log)
    from mpi_run import read_last_dump

    tube = read_last_dump(str(tmp_path / "tube.dump"))
    assert np.sum(tube["type"] == 1) == 1152 and np.sum(tube["type"] == 2) == 144
    dense = (tube["type"] == 1) & (np.abs(tube["x"] - 0.5) < 0.3)
    sparse = (tube["type"] == 2) & (np.abs(tube["x"] - 1.5) < 0.3)
    print("dense", np.mean(tube["c_rho"][dense]), np.std(tube["c_rho"][dense]), "sparse",
          np.mean(tube["c_rho"][sparse]), np.std(tube["c_rho"][sparse]))
    # measured: 0.996 +- 0.3% and 0.1247 +- 0.4%
    for sel, rho in ((dense, 1.0), (sparse, 0.125)):
        assert np.mean(tube["c_rho"][sel]) == pytest.approx(rho, rel=0.01)
        assert np.std(tube["c_rho"][sel]) < 0.01 * rho
