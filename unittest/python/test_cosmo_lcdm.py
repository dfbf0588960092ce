"""The small Lambda-CDM box with gas and dark matter (sphdi.lcdm).

One run: 2 x 32^3 particles (gas + dark matter on offset grids, 2LPT at z = 49, the
package's Planck-like flat Lambda-CDM, box 50 Mpc/h), DISPH with viscosity, PPPM
gravity, fix disph/cosmo to z = 0 without intervention: 310 steps, about 4 minutes
of one core (the SSPH run of doc/cosmology.md takes as long; `make validate` runs
2 x 64^3 of both).

Physics asserted: the Layzer-Irvine cosmic energy equation, with the viscous term
of the Hubble flow, holds to 1 % of the final |W| over the whole run (0.048 %
measured; 0.71 % without the viscous term, which the test also requires to be
several times larger); with a wrong a-factor on W it fails by more than 10 %; the
dark-matter density variance grows as the linear growth factor squared while the
mesh of two spacings is linear (to z = 3), then faster; the gas follows the dark matter; the
gas in halos is hotter than that of the voids by orders of magnitude, and the voids
are below 1 K; the snapshots
open in swiftsimio and yt with the dump's values in their units (Temperatures in K);
a restart mid-run continues the gas + dark-matter box bit for bit.
"""
import numpy as np
import pytest

from sphdi import analysis, cosmo_scenes, lammps_data, lcdm, snapshots, units
from sphdi.cosmology import Cosmology

N = 32
OUTPUTS = (3.0, 1.0, 0.0)


@pytest.fixture(scope="module")
def box(tmp_path_factory):
    out = tmp_path_factory.mktemp("lcdm")
    return out, lcdm.run(str(out), n=N, formulation="disph", outputs=OUTPUTS)


def test_layzer_irvine_energy_equation_holds_to_one_percent_of_w(box):
    _, result = box
    li = result["layzer_irvine"]
    # the run reached z = 0 by itself and clustered: W is negative and dominates
    assert li["a"][-1] == pytest.approx(1.0, rel=1e-12)
    assert li["W"][-1] < -1.5 * li["K"][0]
    assert li["max_violation"] < 0.01
    # the H term is not small (0.4 |W| here): without it the check would fail by far
    assert abs(li["integral"][-1]) > 0.25 * abs(li["W"][-1])
    # the viscous term is what closes the equation once the gas shocks: without it
    # the residual is several times larger (0.71 % against 0.048 % measured)
    assert li["violation_without_viscosity"] > 3 * li["violation"]
    assert min(li["V_visc"]) > -1e-3 * abs(li["W"][-1])     # a virial of repulsive forces


def test_layzer_irvine_sees_a_wrong_a_factor(box):
    """The same energies with W = W_c (no 1/a) violate the equation by more than
    10 % of |W|: the check measures the a-factors."""
    out, result = box
    e = lcdm.read_energies(str(out / lcdm.ENERGY_FILE))
    w_c = e["W_pair"] + e["W_kspace"]
    virial = 3.0 * e["P_disph"] * e["volume"]
    wrong_w = analysis.layzer_irvine(e["a"], e["K"], e["E_gas"], w_c * e["a"], 5.0 / 3.0, pair_virial=virial)
    assert wrong_w["max_violation"] > 0.1
    right = analysis.layzer_irvine(e["a"], e["K"], e["E_gas"], w_c, 5.0 / 3.0, pair_virial=virial)
    assert right["max_violation"] == pytest.approx(result["layzer_irvine"]["max_violation"], rel=1e-12)


def test_dark_matter_clusters_at_the_linear_rate_then_faster_and_the_gas_follows(box):
    _, result = box
    c = Cosmology()
    cl = result["clustering"]
    d = {z: float(c.growth_factor(1.0 / (1.0 + z))) for z in (49.0, 3.0)}
    linear = cl["3"]["dm_variance"] / cl["49"]["dm_variance"]
    # at z = 3 the variance on the 8^3 mesh (9.2 Mpc cells) is still nearly linear:
    # it grows as D^2 (measured 4.6 % faster, the onset of nonlinear growth)
    assert linear == pytest.approx((d[3.0] / d[49.0]) ** 2, rel=0.1)
    variances = [cl[f"{z:g}"]["dm_variance"] for z in (49.0,) + OUTPUTS]
    assert np.all(np.diff(variances) > 0)
    assert cl["0"]["dm_variance"] > 1.0     # nonlinear by z = 0
    for z in OUTPUTS:
        assert cl[f"{z:g}"]["gas_variance"] == pytest.approx(cl[f"{z:g}"]["dm_variance"], rel=0.15)


def test_gas_in_halos_is_hotter_than_in_voids(box):
    _, result = box
    cl = result["clustering"]["0"]
    assert cl["dense_over_thin_temperature"] > 50     # 190 measured (mean temperatures)
    # the voids (the gas below the mean density) kept cooling adiabatically from 45 K
    # at z = 49: below 1 K at z = 0 (over all the gas the median is 2.5e3 K at 2 x 32^3,
    # where more of the gas has gone through shocks)
    assert cl["thin_median_temperature"] < 1.0


def test_snapshots_open_in_swiftsimio_and_yt_with_their_units(box):
    out, result = box
    path = result["snapshots"][-1]
    frame = lammps_data.read_dump(str(out / "dump.z0"))[-1]
    order = np.argsort(frame["id"])
    gas = order[frame["type"][order] == 1]
    sw = pytest.importorskip("swiftsimio")
    data = sw.load(path)
    assert data.metadata.z == pytest.approx(0.0, abs=1e-14)
    ids = data.gas.particle_ids.to_value("").astype(int)
    sel = np.searchsorted(frame["id"][gas], ids)
    x = np.column_stack([frame[k][gas][sel] for k in ("x", "y", "z")])
    box_size = result["box"]
    assert np.allclose(data.metadata.boxsize.to_value("Mpc"), box_size, rtol=1e-12)
    assert np.allclose(data.gas.coordinates.to_value("Mpc"), np.mod(x, box_size), rtol=1e-12, atol=1e-12)
    v = np.column_stack([frame[k][gas][sel] for k in ("vx", "vy", "vz")])
    assert np.allclose(data.gas.velocities.to_value("km/s"), v, rtol=1e-5)
    u = frame["u"][gas][sel]
    assert np.allclose(data.gas.internal_energies.to_physical().to_value("km**2/s**2"), u, rtol=1e-5)
    t = units.temperature_from_internal_energy(u, snapshots.DEFAULT_MU, 5.0 / 3.0)
    assert np.allclose(data.gas.temperatures.to_value("K"), t, rtol=1e-10)
    pytest.importorskip("yt")
    ds = snapshots.load_with_yt(path)
    assert ds.current_redshift == pytest.approx(0.0, abs=1e-12)
    ad = ds.all_data()
    total = ad["all", "Mass"].sum().to_value("g")
    masses = result["masses"]
    assert total == pytest.approx(sum(masses[k] * np.sum(frame["type"] == k) for k in (1, 2))
                                  * units.UNIT_MASS_CGS, rel=1e-12)
    # yt's SWIFT frontend reads the values (it has no unit for this dataset name)
    assert np.allclose(np.sort(ad["PartType0", "Temperatures"].d), np.sort(t), rtol=1e-10)


def _restart_scripts(out):
    """(uninterrupted, first half + write_restart, read_restart + second half) of a
    2 x 8^3 box from z = 49 to z = 9: the same lcdm input, its run split at step 30."""
    scene, _ = cosmo_scenes.write_cosmo_ics(str(out / "ics"), 50.0, 8, 49.0, Cosmology(), seed=3)
    full = lcdm.input_script(scene, "disph", (9.0,), lcdm.Options())
    head, tail = full.split("run 1000000\n")
    setup, fixes = head.split("fix h gas disph/h")
    fixes = "fix h gas disph/h" + fixes
    dump = "write_dump all custom final.dump id x y z vx vy vz c_esph modify sort id format float %.17g\n"
    reference = head + "run 30\nrun 1000000\n" + dump
    first = head + "run 30\nwrite_restart mid.restart\n"
    lines = setup.splitlines()
    reread = "\n".join(["units lj", "atom_style hybrid sph charge", "atom_modify map array",
                        "read_restart mid.restart"] + [ln for ln in lines if ln.split()[:1] in
                                                       (["group"], ["pair_style"], ["pair_coeff"], ["pair_modify"],
                                                        ["kspace_style"], ["kspace_modify"], ["neighbor"],
                                                        ["neigh_modify"])])
    second = reread + "\n" + fixes + "run 1000000\n" + dump
    return reference, first, second


@pytest.mark.parametrize("nprocs", [1, 2])
def test_restart_of_the_gas_and_dark_matter_box_continues_to_round_off(tmp_path, nprocs):
    """write_restart mid-run, read_restart in a new process, continue: the same
    positions, velocities and energies at z = 9 as the run split at the same step
    in one process (run 30 + run 1000000, so both take the setup of a new run at
    step 30); measured: bit for bit on 1 and 2 ranks, 81 steps, fix disph/h's saved h and
    fix disph/cosmo's scale factor carried by the restart file."""
    from sphdi.run import execute

    reference, first, second = _restart_scripts(tmp_path)
    for name, text, where in (("in.ref", reference, "ref"), ("in.first", first, "re"), ("in.second", second, "re")):
        (tmp_path / where).mkdir(exist_ok=True)
        (tmp_path / where / name).write_text(text.replace("read_data ics.data", "read_data ../ics.data"))
        execute(name, str(tmp_path / where), nprocs=nprocs)
    ref = lammps_data.read_dump(str(tmp_path / "ref" / "final.dump"))[-1]
    new = lammps_data.read_dump(str(tmp_path / "re" / "final.dump"))[-1]
    for key in ("x", "y", "z", "vx", "vy", "vz", "c_esph"):
        scale = np.max(np.abs(ref[key]))
        assert np.max(np.abs(new[key] - ref[key])) <= 1e-12 * scale, key
