"""The three standard tests at CI size (doc/theory.md, section 8): the qualitative
claims for DISPH as asserted regression tests, plus the command line and the examples.

Sizes are reduced versions of `make validate` (python -m sphdi validate all);
see doc/validation.md for the full-size numbers.  Every scheme of a test runs
on the same initial particles (periodic glass tiles from sphdi.scenes.glass,
cached under out/cache/).
"""
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from sphdi import run, scenes, tables, validate

ROOT = Path(__file__).resolve().parents[2]

SOD_N = 48          # 3-D Sod tube, n_left; 17.5k particles
SOD_NS = (24, 32, 48)
KH_N = 32           # sharp 4:1 KH in 2-D, particles per unit length in the rho = 1 layer
SQUARE_N = 32       # 2-D hydrostatic square, particles per unit length outside


def _quiet(*args):
    pass


@pytest.fixture(scope="module")
def sod_records(tmp_path_factory):
    out = tmp_path_factory.mktemp("sod")
    return validate.sod(SOD_NS, out=str(out), log=_quiet)


@pytest.fixture(scope="module")
def kh_records(tmp_path_factory):
    out = tmp_path_factory.mktemp("kh")
    # the output cadence of make validate: the same steps, so the same M(t) to 2 tau
    return validate.kh({"2d": (KH_N,)}, schemes=("disph", "ssph"), out=str(out), t_end_tau=2.0,
                       every_tau=0.1, log=_quiet)


@pytest.fixture(scope="module")
def square_records(tmp_path_factory):
    out = tmp_path_factory.mktemp("square")
    return validate.square({"2d": (SQUARE_N,)}, schemes=("disph", "ssph"), out=str(out), times=(1.0, 2.0),
                           log=_quiet)


def _by(records, **kw):
    found = [r for r in records if all(getattr(r, k) == v for k, v in kw.items())]
    assert len(found) == 1, kw
    return found[0]


# --- Sod ---------------------------------------------------------------------


def test_sod_contact_blip_disph_3x_smaller(sod_records):
    """Sod: DISPH has a much smaller pressure blip at the contact than SSPH."""
    d = _by(sod_records, scheme="disph", n=SOD_N).blip
    s = _by(sod_records, scheme="ssph", n=SOD_N).blip
    print(f"contact blip n_left={SOD_N}: disph {d:.3f} ssph {s:.3f}")
    assert s >= 3.0 * d


def test_sod_errors_conservation_and_convergence(sod_records):
    """All three schemes solve the tube: L1 errors of the CI size, energy
    conservation, errors decreasing with resolution, right rarefaction plateau."""
    for scheme in validate.SCHEMES:
        r = _by(sod_records, scheme=scheme, n=SOD_N)
        print(scheme, {k: round(getattr(r, k), 4) for k in ("l1_rho", "l1_p", "l1_vx", "blip",
                                                             "rarefaction_plateau")}, f"energy {r.energy_error:.1e}")
        # measured at n_left = 48: 0.015 / 0.016 / 0.031 (disph, ssph), 0.019 / 0.021 / 0.041 (idealgas)
        slack = 1.0 if scheme != "sph/idealgas" else 1.3
        assert r.l1_rho < 0.02 * slack and r.l1_p < 0.02 * slack and r.l1_vx < 0.04 * slack
        # the rarefaction plateau is right (a cubic lattice gets P = 0.42 here instead of 0.30)
        assert abs(r.rarefaction_plateau - r.p_star) < 0.05 * r.p_star
        limit = 1e-3 if scheme != "sph/idealgas" else 1e-2
        assert abs(r.energy_error) < limit
    orders = tables.convergence_orders(sod_records)
    for scheme in ("disph", "ssph"):
        o = orders[("3d", scheme)]
        print(scheme, "observed order", {k: round(v, 2) for k, v in o.items() if k != "ns"})
        assert o["l1_rho"] > 0.5 and o["l1_p"] > 0.5 and o["l1_vx"] > 0.3


# --- Kelvin-Helmholtz ---------------------------------------------------------


def test_kh_seed_2d_disph_keeps_more_of_the_mode_than_ssph(kh_records):
    """In the sharp 4:1 KH setup (2-D, n = 32) SSPH's surface tension damps the
    seeded mode more than DISPH does: at 1 tau_KH DISPH's mode amplitude is the
    larger one, and so is its mean over the second tau_KH (the samples every 0.1 tau
    in (1, 2] tau).  A single sample at 2 tau is not a statistic at this size: it
    swung from DISPH / SSPH = 0.44 / 0.55 to 1.27 / 0.46 with changes of the h solve
    at the level of its tolerance, while the mean over the second tau stayed in
    DISPH's favour (about 0.55 / 0.31 and 0.67 / 0.36).  The report's stronger forms
    (DISPH 2x SSPH at 2 tau; DISPH >= 2 M(0) and 10x SSPH at 1 tau) depend at this
    size on the initial particle noise, so they are claims of make validate, not
    asserted here: at 1 tau DISPH / SSPH was 0.54 / 0.31, 1.34 / 0.36 and 1.43 / 0.28
    M(0) on glass seeds 0 / 1 / 2, 0.41 / 0.21 on an earlier default glass and
    0.36 / 0.22 on the current one."""
    d = _by(kh_records, scheme="disph")
    s = _by(kh_records, scheme="ssph")
    m_d, m_s = np.array(d.M) / d.M0, np.array(s.M) / s.M0
    print("M/M0 disph", np.round(m_d, 2))
    print("M/M0 ssph ", np.round(m_s, 2))
    assert len(m_d) == len(m_s) == 21      # t = 0, 0.1, ..., 2 tau
    assert d.growth_1tau > s.growth_1tau
    assert m_d[11:].mean() > m_s[11:].mean()


# --- hydrostatic square -----------------------------------------------------------


def test_square_keeps_its_corners_under_disph_only(square_records):
    """Square: at t = 2 the square keeps its corners under DISPH (retention
    >= 0.5) and loses them under SSPH (at least 3x lower)."""
    d = _by(square_records, scheme="disph")
    s = _by(square_records, scheme="ssph")
    d, s = d.at(2.0), s.at(2.0)
    print(f"corner retention t=2: disph {d.corner_retention:.2f} ssph {s.corner_retention:.2f}; "
          f"inside fraction {d.inside_fraction:.3f} / {s.inside_fraction:.3f}")
    assert d.corner_retention >= 0.5
    assert 3.0 * s.corner_retention <= d.corner_retention
    assert d.p_l1 < s.p_l1


def test_square_metrics_nd_is_the_analysis_definition_in_2d(square_records):
    from sphdi import analysis

    rec = _by(square_records, scheme="ssph")
    scene, snap0, snap = rec.scene, rec.maps[0.0], rec.maps[2.0]
    ours = analysis.square_metrics_nd(scene, snap0, snap)
    ref = analysis.square_metrics(snap0["x"], snap0["y"], snap["x"], snap["y"], snap0["type"] == 1,
                                  run.pressure(snap, scene), np.c_[snap["vx"], snap["vy"]])
    for key, value in ref.items():
        assert ours[key] == pytest.approx(value, rel=1e-12, abs=1e-15), key


# --- glass --------------------------------------------------------------------


def test_glass_is_uniform_and_cached(tmp_path, monkeypatch):
    monkeypatch.setenv("SPHDI_CACHE", str(tmp_path))
    frac = scenes.glass(400, 2, shape=(2.0, 1.0), seed=3)
    assert frac.shape == (400, 2) and np.all((frac >= 0) & (frac < 1))
    cached = list((tmp_path / "glass").glob("*.npz"))
    assert len(cached) == 1
    assert float(np.load(cached[0])["scatter"]) < 0.01
    np.testing.assert_array_equal(scenes.glass(400, 2, shape=(2.0, 1.0), seed=3), frac)
    # nearest-neighbor distances of a glass: no close pairs, no holes
    from scipy.spatial import cKDTree

    pos = frac * np.array([2.0, 1.0]) * np.sqrt(400 / 2.0)   # mean spacing 1
    dist, _ = cKDTree(pos, boxsize=[np.sqrt(800.0), np.sqrt(200.0)]).query(pos, k=2)
    assert dist[:, 1].min() > 0.6 and dist[:, 1].max() < 1.4


def test_glass_fill_tiles_regions():
    box = ((0.0, 2.0), (0.0, 0.5), (0.0, 0.5))
    counts, edges, n_tile = scenes.glass_tiles([2.0, 0.5, 0.5], 16.0**3, 3, tile_particles=800)
    assert list(counts) == [2, 1, 1] and n_tile == 1024
    pos = scenes.glass_fill(16, box, 3, tile_particles=800)
    assert len(pos) == np.prod(counts) * n_tile
    for d, (lo, hi) in enumerate(box):
        assert pos[:, d].min() >= lo and pos[:, d].max() < hi


def test_builders_place_particles_on_a_glass_by_default():
    """Equal-mass particles on a relaxed glass unless a lattice is asked
    for; the glass start has no lattice rows (nearest-neighbor distances scatter)
    while a cubic start has one spacing.  McNally's rows are the exception."""
    from scipy.spatial import cKDTree

    glass = scenes.square(n=24, dimension=2)
    cubic = scenes.square(n=24, dimension=2, lattice_kind="cubic")
    assert glass.meta["lattice_kind"] == "glass" and cubic.meta["lattice_kind"] == "cubic"
    assert scenes.sod(n_left=16, dimension=2).meta["lattice_kind"] == "glass"
    assert scenes.kelvin_helmholtz("seed", n=16).meta["lattice_kind"] == "glass"
    assert scenes.kelvin_helmholtz("mcnally", n=32).meta["lattice_kind"] == "cubic"

    def nn_scatter(scene):
        outer = scene.type == 2
        d, _ = cKDTree(scene.x[outer, :2], boxsize=1.0).query(scene.x[outer, :2], k=2)
        return np.std(d[:, 1]) / np.mean(d[:, 1])

    assert nn_scatter(cubic) < 0.02 < nn_scatter(glass)
    np.testing.assert_allclose(np.mean(glass.mass), np.mean(cubic.mass), rtol=0.05)


# --- command line and examples ---------------------------------------------------


def _cli(*args, cwd):
    return subprocess.run([sys.executable, "-m", "sphdi", *args], cwd=cwd, check=True, capture_output=True,
                          text=True)


@pytest.mark.parametrize("example,name,n", [("sod", "sod", 64), ("kelvin-helmholtz", "kh", 64),
                                            ("kelvin-helmholtz", "mcnally", 128), ("square", "square", 32)])
def test_examples_are_what_the_scene_command_writes(tmp_path, example, name, n):
    """The checked-in input scripts of examples/ are exactly what the documented
    one-liner `python -m sphdi scene NAME --n N -o NAME.data --scripts` writes."""
    _cli("scene", name, "--n", str(n), "-o", f"{name}.data", "--scripts", cwd=tmp_path)
    scripts = sorted(p.name for p in tmp_path.glob(f"in.{name}.*"))
    assert scripts == sorted(p.name for p in (ROOT / "examples" / example).glob(f"in.{name}.*"))
    for script in scripts:
        assert (tmp_path / script).read_text() == (ROOT / "examples" / example / script).read_text(), script


def test_scene_scripts_run_with_lmp(tmp_path):
    """A generated input script runs with the venv's lmp and its dumps give the metrics."""
    _cli("scene", "sod", "--n", "16", "-o", "sod.data", "--scripts", "--lattice", "hcp", cwd=tmp_path)
    lmp = os.path.join(os.path.dirname(sys.executable), "lmp")
    subprocess.run([lmp, "-in", "in.sod.disph", "-screen", "none", "-log", "log.lammps"], cwd=tmp_path, check=True)
    dumps = sorted(p.name for p in tmp_path.glob("dump.t.*"))
    out = _cli("metrics", "sod", "--n", "16", "--lattice", "hcp", *dumps, cwd=tmp_path).stdout
    assert "L1(rho)=" in out and "blip=" in out
    # one continuous run, a snapshot exactly at each output time (TIME is %.16g)
    assert "(t=0.1)" in out and "(t=0.2)" in out


def test_records_round_trip(sod_records, kh_records, square_records, tmp_path):
    """The records of the three tests written to JSON and read back are the same
    records (their kinds, the square's states per time) and give the same tables
    and claims to the letter; the snapshots stay in memory only."""
    from sphdi import records

    # and a run that did not happen: sph/idealgas cannot represent the square's gamma
    missing = records.Square(test="square", variant="2d", scheme="sph/idealgas", n=SQUARE_N, N=square_records[0].N,
                             dimension=2, gamma=5 / 3, not_applicable=validate.NOT_APPLICABLE)
    recs = sod_records + kh_records + square_records + [missing]
    path = tmp_path / "results.json"
    validate.save_records(recs, str(path))
    again = validate.load_records(str(path))
    assert again == recs
    assert [type(r) for r in again] == [type(r) for r in recs]
    assert all(isinstance(s, records.SquareState) for r in again if r.test == "square" and r.measured
               for s in r.states)
    assert all(r.scene is None and r.maps is None for r in again)
    assert tables.markdown_tables(again) == tables.markdown_tables(recs)
    assert validate.NOT_APPLICABLE in tables.square_table(again)
    assert validate.claims(again) == validate.claims(recs)
    assert {c[0] for c in validate.claims(recs)} == {validate.CLAIMS[k].text for k in (0, 1, 2)}
