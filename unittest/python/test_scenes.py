"""Tests of sphdi.scenes (initial conditions) and sphdi.lammps_data (file I/O)."""

import numpy as np
import pytest
from scipy.spatial import cKDTree

from sphdi import lammps_data, scenes


def _sod2():
    return scenes.sod(n_left=64, dimension=2, lattice_kind="cubic")


def _sod3():
    return scenes.sod(n_left=24, dimension=3, lattice_kind="cubic")


def _kh2():
    return scenes.kelvin_helmholtz("seed", n=32, dimension=2, lattice_kind="cubic")


def _kh3():
    return scenes.kelvin_helmholtz("seed", n=16, dimension=3, lattice_kind="cubic")


def _kh_slab():
    return scenes.kelvin_helmholtz("seed", n=32, dimension=3, slab_thickness=0.1,
                                   lattice_kind="cubic")


def _square2():
    return scenes.square(n=32, dimension=2, lattice_kind="cubic")


def _square2_hex():
    return scenes.square(n=40, dimension=2, lattice_kind="hex")


def _square3():
    return scenes.square(n=16, dimension=3, lattice_kind="cubic")


def _uniform3_fcc():
    return scenes.uniform(8, 3, lattice_kind="hcp")


def _mcnally():
    return scenes.kelvin_helmholtz("mcnally", n=64)


def _mcnally_hex():
    return scenes.kelvin_helmholtz("mcnally", n=48, lattice_kind="hex")


REGION_SCENES = [_sod2, _sod3, _kh2, _kh3, _kh_slab, _square2, _square2_hex, _square3, _uniform3_fcc]
def _mcnally_ratio4():
    return scenes.kelvin_helmholtz("mcnally", n=40, density_ratio=4.0)


ALL_SCENES = REGION_SCENES + [_mcnally, _mcnally_hex, _mcnally_ratio4]


def _dense_mask(scene):
    """Geometric membership of the dense (type 1) region, computed independently."""
    x = scene.x[:, :scene.dimension]
    name = scene.meta["name"]
    if name == "sod":
        return np.abs(x[:, 0]) < 0.5
    if name in ("kh_seed", "kh_mcnally"):
        return (x[:, 1] >= 0.25) & (x[:, 1] < 0.75)
    if name == "square":
        return np.all(np.abs(x - 0.5) < 0.25, axis=1)
    return np.ones(len(x), dtype=bool)


def _box_volume(scene):
    return np.prod([hi - lo for lo, hi in scene.box[:scene.dimension]])


@pytest.mark.parametrize("build", ALL_SCENES)
def test_scene_fields_consistent(build):
    scene = build()
    n = scene.n
    assert scene.x.shape == (n, 3) and scene.v.shape == (n, 3)
    for arr in (scene.mass, scene.u, scene.rho, scene.type):
        assert arr.shape == (n,)
    assert np.all(scene.mass == scene.mass[0]), "equal masses"
    assert scene.type.min() >= 1
    np.testing.assert_array_equal(scene.type == 1, _dense_mask(scene))
    if scene.dimension == 2:
        assert np.all(scene.x[:, 2] == 0.0) and np.all(scene.v[:, 2] == 0.0)
        zlo, zhi = scene.box[2]
        assert zlo < 0.0 < zhi
    for d in range(scene.dimension):
        lo, hi = scene.box[d]
        assert np.all(scene.x[:, d] >= lo) and np.all(scene.x[:, d] < hi)
    pressure = scene.meta.get("pressure", None)
    if scene.meta["name"] == "sod":
        np.testing.assert_allclose(scene.pressure, np.where(scene.type == 1, 1.0, 0.1), rtol=1e-12)
    elif pressure is not None:
        np.testing.assert_allclose(scene.pressure, pressure, rtol=1e-12)


@pytest.mark.parametrize("build", REGION_SCENES)
def test_region_densities(build):
    """Particles per region / region volume * mass = nominal density within 2%."""
    scene = build()
    dense = _dense_mask(scene)
    total = _box_volume(scene)
    if scene.meta["name"] == "uniform":
        volumes = {True: total}
    elif scene.meta["name"] == "sod":
        volumes = {True: total / 2.0, False: total / 2.0}
    elif scene.meta["name"] == "kh_seed":
        volumes = {True: total / 2.0, False: total / 2.0}
    else:
        inner = scene.meta["side"] ** scene.dimension
        volumes = {True: inner, False: total - inner}
    nominal = {r["type"] == 1: r["density_nominal"] for r in scene.meta["regions"]}
    for is_dense, volume in volumes.items():
        count = np.count_nonzero(dense == is_dense)
        assert count * scene.mass[0] / volume == pytest.approx(nominal[is_dense], rel=0.02)
        np.testing.assert_allclose(scene.rho[dense == is_dense], count * scene.mass[0] / volume, rtol=1e-12)


@pytest.mark.parametrize("build", ALL_SCENES)
def test_periodic_tiling_no_close_pairs(build):
    """No two particles (including periodic images) closer than half the smaller spacing."""
    scene = build()
    dim = scene.dimension
    lo = np.array([b[0] for b in scene.box[:dim]])
    size = np.array([b[1] - b[0] for b in scene.box[:dim]])
    tree = cKDTree(scene.x[:, :dim] - lo, boxsize=size)
    dist, _ = tree.query(scene.x[:, :dim] - lo, k=2)
    assert dist[:, 1].min() >= 0.5 * scene.meta["spacing_min"]


def test_sod_layout():
    scene = _sod2()
    meta = scene.meta
    assert meta["domain"] == (-1.0, 1.0) and meta["x_interface"] == 0.5
    assert scene.box[0] == (-1.0, 1.0)
    assert meta["left"]["rho"] == pytest.approx(1.0) and meta["right"]["rho"] == pytest.approx(0.125, rel=0.02)
    assert np.all(scene.v == 0.0)
    # Mirror symmetry of the particle distribution about x = 0 (modulo the period).
    mirrored = -1.0 + np.mod(1.0 - scene.x[:, 0], 2.0)
    np.testing.assert_allclose(np.sort(scene.x[:, 0]), np.sort(mirrored), atol=1e-12)


def test_kh_seed_velocities():
    scene = _kh2()
    dense = scene.type == 1
    assert np.all(scene.v[dense, 0] == 0.5) and np.all(scene.v[~dense, 0] == -0.5)
    x, y = scene.x[:, 0], scene.x[:, 1]
    expected = 0.025 * np.sin(4.0 * np.pi * x) * (np.exp(-(y - 0.25) ** 2 / 0.005) + np.exp(-(y - 0.75) ** 2 / 0.005))
    np.testing.assert_allclose(scene.v[:, 1], expected)
    assert scene.meta["tau_kh"] == pytest.approx(1.25)
    slab = _kh_slab()
    assert slab.box[2] == (0.0, 0.1)


@pytest.mark.parametrize("build", [_mcnally, _mcnally_hex, _mcnally_ratio4])
def test_mcnally_profile(build):
    """Equal-mass rows follow the cumulative mass of the smooth profile (McNally's
    rho 1 | 2, or the sharp setup's contrast 1 | 4)."""
    scene = build()
    r2 = scene.meta["rho2"]
    m = scene.mass[0]
    assert scene.n * m == pytest.approx(0.5 * (1.0 + r2), rel=1e-12)
    y = np.sort(scene.x[:, 1])
    rows = np.unique(y)
    assert len(rows) == scene.meta["rows"]
    max_row = max(np.count_nonzero(scene.x[:, 1] == r) for r in rows)
    for y_cut in np.linspace(0.02, 0.98, 49):
        # Analytic mass below y_cut: M(y) on [0, 1/2], mirrored above.
        yy = np.linspace(0.0, y_cut, 20001)
        mass_below = np.trapezoid(_mcnally_rho(yy, r2), yy)
        assert abs(np.count_nonzero(y < y_cut) - mass_below / m) <= max_row
    np.testing.assert_allclose(scene.rho, _mcnally_rho(scene.x[:, 1], r2))
    assert scene.v[:, 1] == pytest.approx(0.01 * np.sin(4.0 * np.pi * scene.x[:, 0]))
    far = np.abs(scene.x[:, 1] - 0.5) < 0.05    # 8 smoothing lengths from the interfaces
    assert np.allclose(scene.v[far, 0], -0.5, atol=1e-3) and np.allclose(scene.rho[far], r2, atol=1e-3)
    assert scene.meta["tau_kh"] == pytest.approx((1 + r2) * 0.5 / np.sqrt(r2))


def _mcnally_rho(y, r2=2.0):
    """McNally et al. (2012) density profile (rho1 = 1, rho2), written out piecewise."""
    r1, L = 1.0, 0.025
    rm = 0.5 * (r1 - r2)
    return np.select([y < 0.25, y < 0.5, y < 0.75],
                     [r1 - rm * np.exp((y - 0.25) / L), r2 + rm * np.exp((0.25 - y) / L),
                      r2 + rm * np.exp((y - 0.75) / L)],
                     r1 - rm * np.exp((0.75 - y) / L))


def test_lattice_counts_and_jitter():
    box = ((0.0, 1.0), (0.0, 0.5), (0.0, 1.0))
    pos = scenes.lattice("cubic", 10, box, 2)
    assert pos.shape == (50, 3) and np.all(pos[:, 2] == 0.0)
    hexa = scenes.lattice("hex", 20, box, 2)
    assert len(hexa) == pytest.approx(200, rel=0.05)
    fcc = scenes.lattice("hcp", 8, box, 3)
    assert len(fcc) == pytest.approx(256, rel=0.05) and len(fcc) % 4 == 0
    a = scenes.lattice("cubic", 10, box, 3, jitter=0.1, seed=3)
    b = scenes.lattice("cubic", 10, box, 3, jitter=0.1, seed=3)
    c = scenes.lattice("cubic", 10, box, 3)
    np.testing.assert_array_equal(a, b)
    assert 0.0 < np.abs(a - c).max() <= 0.1 * 0.1 + 1e-12
    with pytest.raises(ValueError):
        scenes.lattice("bcc", 10, box, 3)


def test_data_file_round_trip(tmp_path):
    scene = _square2()
    path = tmp_path / "square.data"
    lammps_data.write_data(path, scene)
    text = path.read_text()
    assert f"{scene.n} atoms" in text and "2 atom types" in text and "Atoms # sph" in text
    data = lammps_data.read_data(path)
    np.testing.assert_array_equal(data["id"], np.arange(1, scene.n + 1))
    np.testing.assert_array_equal(data["type"], scene.type)
    np.testing.assert_array_equal(data["x"], scene.x)
    np.testing.assert_array_equal(data["v"], scene.v)
    np.testing.assert_array_equal(data["rho"], scene.rho)
    np.testing.assert_array_equal(data["esph"], scene.mass * scene.u)
    np.testing.assert_array_equal(data["cv"], 1.0)
    assert data["masses"] == {1: scene.mass[0], 2: scene.mass[0]}
    assert data["box"] == scene.box


def test_data_file_rejects_bad_scenes(tmp_path):
    scene = scenes.uniform(4, 2, lattice_kind="cubic")
    scene.mass[0] *= 2.0
    with pytest.raises(ValueError):
        lammps_data.write_data(tmp_path / "bad.data", scene)
    scene = scenes.uniform(4, 2, lattice_kind="cubic")
    scene.x[0, 0] = 1.0
    with pytest.raises(ValueError):
        lammps_data.write_data(tmp_path / "bad.data", scene)


def test_read_dump(tmp_path):
    path = tmp_path / "dump.txt"
    snapshots = []
    for step, ids in ((0, [3, 1, 2]), (100, [2, 3, 1])):
        lines = ["ITEM: TIMESTEP", str(step), "ITEM: NUMBER OF ATOMS", "3",
                 "ITEM: BOX BOUNDS pp pp pp", "0 1", "0 1", "-0.05 0.05",
                 "ITEM: ATOMS id type x y z c_rho[1] element"]
        lines += [f"{i} {1 + i % 2} {0.1 * i} {0.2 * i + step} 0 {i * 1.5} H" for i in ids]
        snapshots.append("\n".join(lines))
    path.write_text("\n".join(snapshots) + "\n")
    out = lammps_data.read_dump(path)
    assert [s["timestep"] for s in out] == [0, 100]
    for snap, step in zip(out, (0, 100)):
        np.testing.assert_array_equal(snap["id"], [1, 2, 3])
        assert snap["id"].dtype.kind == "i" and snap["type"].dtype.kind == "i"
        np.testing.assert_allclose(snap["y"], 0.2 * np.arange(1, 4) + step)
        np.testing.assert_allclose(snap["c_rho[1]"], 1.5 * np.arange(1, 4))
        assert list(snap["element"]) == ["H", "H", "H"]
        assert snap["box"].shape == (3, 2) and snap["box_flags"] == "pp pp pp"
        assert snap["columns"] == ["id", "type", "x", "y", "z", "c_rho[1]", "element"]


@pytest.mark.parametrize("nprocs,triclinic", [(1, False), (2, False), (2, True)])
def test_binary_dump_reads_as_the_text_dump_of_the_same_state(tmp_path, nprocs, triclinic):
    """LAMMPS writes one state as a binary dump (one block per rank) and as text
    with 17 digits: read_dump gives the same snapshots, every double exactly,
    with the time, the box (a triclinic one with its tilt factors), the boundary
    flags, the column names given by colname and integer ids sorted."""
    from mpi_run import lmp_mpi

    region = "prism 0 2 0 1 -0.5 0.5 0.3 0.1 -0.2" if triclinic else "block 0 2 0 1 -0.5 0.5"
    columns = "id type x y z vx c_ke"
    script = f"""units lj
boundary p p f
region box {region}
create_box 2 box
create_atoms 1 random 37 4871 box
create_atoms 2 random 11 913 box
mass * 1.0
velocity all create 1.3 2297
compute ke all ke/atom
timestep 0.0123
run 3
write_dump all custom state.txt {columns} modify time yes colname c_ke kinetic format float %.17g
write_dump all custom state.bin {columns} modify time yes colname c_ke kinetic
"""
    lmp_mpi(nprocs, script, str(tmp_path))
    text, binary = (lammps_data.read_dump(tmp_path / name) for name in ("state.txt", "state.bin"))
    assert len(text) == len(binary) == 1
    t, b = text[0], binary[0]
    assert b["columns"] == t["columns"] == ["id", "type", "x", "y", "z", "vx", "kinetic"]
    assert (b["timestep"], b["natoms"], b["box_flags"]) == (t["timestep"], t["natoms"], t["box_flags"]) == (
        3, 48, ("xy xz yz " if triclinic else "") + "pp pp ff")
    assert b["time"] == t["time"] == pytest.approx(3 * 0.0123, rel=1e-15)
    np.testing.assert_array_equal(b["box"], t["box"])
    assert b["box"].shape == ((3, 3) if triclinic else (3, 2))
    for name in t["columns"]:
        assert b[name].dtype == t[name].dtype, name
        np.testing.assert_array_equal(b[name], t[name], err_msg=name)
    np.testing.assert_array_equal(b["id"], np.arange(1, 49))


def test_binary_dump_cut_short_names_the_file(tmp_path):
    path = tmp_path / "cut.bin"
    path.write_bytes(np.array([-10], dtype="<i8").tobytes() + b"DUMPCUSTOM" + np.array([1, 2], dtype="<i4").tobytes())
    with pytest.raises(ValueError, match="cut.bin: binary dump ends inside a snapshot"):
        lammps_data.read_dump(path)
    path.write_bytes(b"ITEM: TIMESTEP\n")
    with pytest.raises(ValueError, match="not a LAMMPS binary dump"):
        lammps_data.read_dump(path)
