"""The Zel'dovich pancake (sphdi.pancake): Einstein-de Sitter, gas only with PPPM
self-gravity, 64 Mpc/h, caustic at z = 1, 100 K at z = 100; 64 x 4 x 4 particles,
100 neighbors, viscosity alpha 1 beta 2 (about 5 s per run).

Before the caustic the gas must follow the Zel'dovich solution; after it a shock
must have heated the centre by many orders of magnitude and moved outwards.  The
numbers measured at this size are in doc/cosmology.md ("The Zel'dovich pancake");
the tolerances are about twice them."""
import numpy as np
import pytest

from sphdi import analysis, cosmo_scenes, pancake
from sphdi.cosmology import adiabatic_temperature, zeldovich_plane_wave

REDSHIFTS = (3.0, 1.5, 0.5, 0.0)
RUNS = {"disph": ("disph", 1.0), "ssph": ("ssph", 1.0), "disph_k0.1": ("disph", 0.1)}


@pytest.fixture(scope="module")
def scene():
    return cosmo_scenes.pancake(n=64, cross_section=4)


@pytest.fixture(scope="module", params=sorted(RUNS))
def run(request, scene, tmp_path_factory):
    formulation, exponent = RUNS[request.param]
    workdir = tmp_path_factory.mktemp(f"pancake_{request.param}")
    frames, paths, _ = pancake.run(scene, formulation, str(workdir), REDSHIFTS,
                                   pancake.Options(exponent=exponent))
    return request.param, frames, paths, pancake.measure(scene, frames)


def test_scene_is_the_zeldovich_solution_at_the_start(scene):
    """The initial lattice: x, v and the overdensity of the exact wave at z = 100,
    the isentropic temperature (100 K at the mean density), the mean density of the
    Einstein-de Sitter universe, the caustic at the centre."""
    meta = scene.meta
    a_i = meta["scale_factor"]
    x, v, overdensity = zeldovich_plane_wave(meta["q"] - 32.0, a_i, 0.5, 2 * np.pi / 64.0, meta["cosmology"])
    assert a_i == pytest.approx(1 / 101.0) and meta["caustic_scale_factor"] == 0.5
    np.testing.assert_allclose(scene.x[:, 0], x + 32.0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(scene.v[:, 0], v, rtol=1e-14)
    assert np.max(np.abs(v)) == pytest.approx(100.0 * np.sqrt(a_i) / 0.5 / (2 * np.pi / 64.0), rel=2e-3)
    T = pancake.temperature(scene, {"u": scene.u})
    np.testing.assert_allclose(T, adiabatic_temperature(overdensity, a_i, a_i, 100.0), rtol=1e-12)
    assert T.min() < 100.0 < T.max()
    total = scene.mass.sum() / (64.0 * 4.0 * 4.0)
    assert total == pytest.approx(meta["cosmology"].critical_density, rel=1e-14)


def test_before_the_caustic_the_gas_follows_zeldovich(run):
    """z = 3 (D/D_c = 0.5): positions, density, velocity and temperature everywhere.
    Measured: density L1 0.39 % (DISPH) / 0.21 % (SSPH, DISPH k = 0.1), max 1.1 %;
    velocity L1 5.3e-4 of the amplitude; temperature L1 0.14 %.
    z = 1.5 (D/D_c = 0.8): the centre already converges physically and the
    artificial viscosity heats it (T up to 1e6 K instead of 0.1 K), so the
    temperature and the DISPH (k = 1) density are compared where the gas still
    expands (the kernel outside the converging part: 59 % of the mass).  Measured
    there: density L1 0.95 % (DISPH) / 0.35 % (SSPH), temperature L1 0.28 % / 0.22 %;
    everywhere: SSPH density L1 1.5 %, DISPH k = 0.1 3.5 %, velocity L1 1.9-2.4e-3."""
    name, _, _, metrics = run
    early, late = metrics[3.0], metrics[1.5]
    assert early["x_max"] < 0.02                     # Mpc/h, the spacing is 1
    assert early["rho_l1"] < 0.008 and early["rho_max"] < 0.02
    assert early["v_l1"] < 1e-3 and early["v_max"] < 3e-3
    assert early["T_l1"] < 0.003 and early["T_max"] < 0.008
    assert late["x_max"] < 0.02
    assert late["v_l1"] < 5e-3 and late["v_max"] < 0.03
    assert 0.5 < late["expanding_fraction"] < 0.7
    assert late["rho_l1_expanding"] < 0.02 and late["T_l1_expanding"] < 0.006
    if name == "ssph":
        assert late["rho_l1"] < 0.02                  # the 2 % target everywhere
    if name == "disph_k0.1":
        assert late["rho_l1"] < 0.06


def test_after_the_caustic_a_shock_heats_the_centre_and_moves_out(run, scene):
    """z = 0: the central gas (1/32 of the mass) has 1e8 times the initial entropy
    (measured 1.1e8 DISPH, 1.5e8 SSPH and DISPH k = 0.1; T 1.2e7-1.3e7 K), 28-41 times
    what the pre-caustic viscous heating gave it at z = 1.5, and about what it had at
    z = 0.5 (ratio 0.74-1.5: after its shock the centre evolves adiabatically); the
    shocked mass grows from z = 0.5 (0.53-0.56) to z = 0 (0.66-0.72), and the shock
    sits 3.5 (DISPH), 5.1 (DISPH k = 0.1) and 7.3 (SSPH) Mpc/h from the centre at this
    resolution (4.0-5.6 with 128 particles along x)."""
    _, frames, _, metrics = run
    a_i = scene.meta["scale_factor"]
    entropy0 = pancake.entropy(scene, {"u": scene.u, "rho": scene.rho}, a_i)[0]
    precaustic = analysis.pancake_shock(frames[1.5]["x"], pancake.temperature(scene, frames[1.5]),
                                        pancake.entropy(scene, frames[1.5], 0.4), 1.0, entropy0, 32.0, 64.0)
    mid, end = metrics[0.5], metrics[0.0]
    assert end["central_entropy"] > 3e7
    assert end["central_entropy"] > 10 * precaustic["central_entropy"]
    assert 0.5 < end["central_entropy"] / mid["central_entropy"] < 2.0
    assert 5e6 < end["central_temperature"] < 3e7
    assert 0.6 < end["shocked_fraction"] < 0.8 and end["shocked_fraction"] > mid["shocked_fraction"] + 0.05
    assert 2.5 < end["x_shock"] < 9.0


def test_snapshots_open_in_swiftsimio_with_units(run, scene):
    """The run's HDF5 snapshots (names with 'pancake'): swiftsimio reads the
    redshift, comoving Mpc, peculiar km/s, physical u and comoving densities equal
    to the dump's."""
    sw = pytest.importorskip("swiftsimio")
    name, frames, paths, _ = run
    assert len(paths) == len(REDSHIFTS) and all("pancake" in p.rsplit("/", 1)[-1] for p in paths)
    for z, path in zip(REDSHIFTS, paths):
        data = sw.load(path)
        frame = frames[z]
        assert data.metadata.z == pytest.approx(z, abs=1e-12)
        assert np.allclose(data.metadata.boxsize.to_value("Mpc"), [64.0, 4.0, 4.0], rtol=1e-12)
        gas = data.gas
        ids = gas.particle_ids.to_value("").astype(int)
        np.testing.assert_array_equal(ids, frame["id"])
        assert gas.coordinates.comoving
        np.testing.assert_allclose(gas.coordinates.to_value("Mpc")[:, 0], np.mod(frame["x"], 64.0), rtol=1e-12)
        np.testing.assert_allclose(gas.velocities.to_value("km/s")[:, 0], frame["vx"], rtol=1e-5)
        u = gas.internal_energies.to_physical().to_value("km**2/s**2")
        np.testing.assert_allclose(u, frame["u"], rtol=1e-5)
        np.testing.assert_allclose(gas.densities.to_value("Msun/Mpc**3"), 1e10 * frame["rho"], rtol=1e-5)


@pytest.mark.parametrize("run", ["disph", "ssph"], indirect=True)
def test_example_is_the_driver_run(run, tmp_path):
    """examples/cosmology/pancake/in.pancake (plain LAMMPS, the lattice displaced in the
    script) is the run of the driver: the errors it prints are the driver's metrics
    to the 4 digits it prints, and the numbers of its README."""
    from pathlib import Path

    from mpi_run import lmp_mpi

    name, _, _, metrics = run
    text = (Path(__file__).parents[2] / "examples" / "cosmology" / "pancake" / "in.pancake").read_text()
    log = lmp_mpi(1, f"variable scheme index {name}\n" + text, str(tmp_path))
    lines = {l.split(":")[0]: l.split()[1:] for l in log.splitlines() if l.startswith("z=")}
    z3 = dict(zip(lines["z=3"][0::2], map(float, lines["z=3"][1::2])))
    z15 = dict(zip(lines["z=1.5"][0::2], map(float, lines["z=1.5"][1::2])))
    assert z3["rho_L1"] == pytest.approx(metrics[3.0]["rho_l1"], rel=1e-3)
    assert z3["v_L1"] == pytest.approx(metrics[3.0]["v_l1"], rel=1e-3)
    assert z3["T_L1"] == pytest.approx(metrics[3.0]["T_l1"], rel=1e-3)
    assert z15["rho_L1"] == pytest.approx(metrics[1.5]["rho_l1"], rel=1e-3)
    readme = (Path(__file__).parents[2] / "examples" / "cosmology" / "pancake" / "README.md").read_text()
    assert f"rho_L1 {lines['z=3'][3]} " in readme


@pytest.mark.parametrize("run", ["disph"], indirect=True)
def test_one_and_two_ranks_agree_before_the_caustic(run, scene, tmp_path):
    """The same run on 2 MPI ranks to z = 3: positions, velocities, energies and
    densities agree to round-off (measured 1.2e-14 Mpc/h, 1.6e-15 of the velocity
    amplitude, 1.6e-15 and 2.4e-15 relative)."""
    _, frames, _, _ = run
    two, _, _ = pancake.run(scene, "disph", str(tmp_path), (3.0,), pancake.Options(nprocs=2))
    one, other = frames[3.0], two[3.0]
    np.testing.assert_array_equal(one["id"], other["id"])
    np.testing.assert_allclose(other["x"], one["x"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(other["vx"], one["vx"], rtol=0, atol=1e-12 * np.max(np.abs(one["vx"])))
    np.testing.assert_allclose(other["u"], one["u"], rtol=1e-12)
    np.testing.assert_allclose(other["rho"], one["rho"], rtol=1e-12)


@pytest.fixture(scope="module")
def dm_scene():
    return cosmo_scenes.pancake(n=64, cross_section=4, baryon_fraction=pancake.DARK_MATTER_BARYON_FRACTION)


def test_dark_matter_scene_is_the_same_wave_on_the_offset_lattice(dm_scene):
    """With dark matter: 0.16 of the mass in the gas (type 1), the dark matter (type 2) on
    the lattice shifted by half a spacing along every axis, both at the exact Zel'dovich
    displacement and velocity of their own Lagrangian coordinate, the gas density that
    of the gas's mean density."""
    meta, scene = dm_scene.meta, dm_scene
    gas, dm = scene.type == 1, scene.type == 2
    assert gas.sum() == dm.sum() == 64 * 16 and meta["types"] == {"gas": 1, "dark_matter": 2}
    cosmology = meta["cosmology"]
    assert cosmology.Omega_m == 1.0 and cosmology.Omega_b == pytest.approx(0.16, rel=1e-14)
    volume = 64.0 * 4.0 * 4.0
    assert scene.mass[gas].sum() / volume == pytest.approx(0.16 * cosmology.critical_density, rel=1e-13)
    assert scene.mass.sum() / volume == pytest.approx(cosmology.critical_density, rel=1e-13)
    np.testing.assert_allclose(np.mod(meta["q"][gas] - meta["q"][dm], 1.0), 0.5, atol=1e-12)
    np.testing.assert_allclose(np.mod(scene.x[gas, 1:] - scene.x[dm, 1:], 1.0), 0.5, atol=1e-12)
    x, v, overdensity = zeldovich_plane_wave(meta["q"] - 32.0, meta["scale_factor"], 0.5, 2 * np.pi / 64.0,
                                             cosmology)
    np.testing.assert_allclose(scene.x[:, 0], np.mod(x + 32.0, 64.0), rtol=0, atol=1e-12)
    np.testing.assert_allclose(scene.v[:, 0], v, rtol=1e-14)
    np.testing.assert_allclose(scene.rho[gas], 0.16 * cosmology.critical_density * overdensity[gas], rtol=1e-13)
    assert np.all(scene.u[dm] == 0.0) and np.all(scene.u[gas] > 0.0)


@pytest.mark.parametrize("formulation", ["disph", "ssph"])
def test_with_dark_matter_both_species_follow_zeldovich(dm_scene, formulation, tmp_path):
    """Gas and dark matter (baryon fraction 0.16) before the caustic, n = 64, the
    driver's defaults (softening 0.1 spacings). Measured at z = 3: gas density L1
    0.42 % (DISPH) / 0.25 % (SSPH), max 1.2 / 0.78 %, velocity L1 6.3e-4 of the
    amplitude, dark-matter positions within 0.0034 Mpc/h and velocities 2.5e-4 (L1);
    at z = 1.5 SSPH's gas density L1 1.64 % everywhere (the 2 % target; DISPH k = 1 is off
    in the viscously heated centre, as without dark matter: 1.0 % where the gas still
    expands), the dark matter within 0.0073 Mpc/h and 1.3e-3 (L1)."""
    frames, paths, _ = pancake.run(dm_scene, formulation, str(tmp_path), (3.0, 1.5))
    assert all(p.rsplit("/", 1)[-1].startswith("pancake_dm_") for p in paths)
    metrics = pancake.measure(dm_scene, frames)
    early, late = metrics[3.0], metrics[1.5]
    assert early["x_max"] < 0.02 and early["dm_x_max"] < 0.01
    assert early["rho_l1"] < 0.008 and early["rho_max"] < 0.025
    assert early["v_l1"] < 1.5e-3 and early["dm_v_l1"] < 5e-4
    assert early["T_l1"] < 0.004
    assert late["x_max"] < 0.03 and late["dm_x_max"] < 0.015 and late["dm_v_l1"] < 3e-3
    assert late["rho_l1_expanding"] < 0.02
    if formulation == "ssph":
        assert late["rho_l1"] < 0.02                  # the 2 % target everywhere
    sw = pytest.importorskip("swiftsimio")
    data, frame = sw.load(paths[0]), frames[3.0]
    dm = frame["type"] == 2
    np.testing.assert_array_equal(data.dark_matter.particle_ids.to_value("").astype(int), frame["id"][dm])
    np.testing.assert_allclose(data.dark_matter.coordinates.to_value("Mpc")[:, 0], np.mod(frame["x"][dm], 64.0),
                               rtol=1e-12)
    np.testing.assert_allclose(data.dark_matter.masses.to_value("Msun"), 1e10 * dm_scene.mass[dm_scene.type == 2],
                               rtol=1e-6)
