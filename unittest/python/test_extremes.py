"""Stability at the extremes, at reduced size: the assertions behind
doc/stability.md, whose full-size table `python -m sphdi extremes` writes.

Sizes (particles): Sedov 2-D 4080, 3-D 32000; Noh 2-D 7218; square 1024;
blob 2-D 802; NNGB 1728; graded disc 4544; glass 1024; Sod 1218.  Every LAMMPS
run is a separate `lmp` process (sphdi.extremes.run_case), so a LAMMPS error
ends only that case and its message is checked.
"""
import os
import re
import shutil

import numpy as np
import pytest

from sphdi import extremes, scenes
from sphdi.exact import sedov

# ---------------------------------------------------------------------------
# The self-similar Sedov-Taylor solution
# ---------------------------------------------------------------------------

def test_sedov_xi0_values():
    assert sedov.xi0(5 / 3, 3) == pytest.approx(1.1517, abs=2e-4)    # the 1.15 of the literature
    assert sedov.xi0(5 / 3, 2) == pytest.approx(1.1538, abs=2e-4)
    assert sedov.xi0(1.4, 3) == pytest.approx(1.0328, abs=2e-4)      # Kamm & Timmes (2007)
    assert sedov.xi0(1.4, 2) == pytest.approx(1.0040, abs=2e-4)


@pytest.mark.parametrize("gamma,dim", [(5 / 3, 3), (5 / 3, 2), (1.4, 3), (1.4, 2)])
def test_sedov_closed_form_matches_the_odes(gamma, dim):
    assert sedov.xi0(gamma, dim) == pytest.approx(sedov.xi0_ode(gamma, dim), rel=2e-5)


@pytest.mark.parametrize("dim", [2, 3])
def test_sedov_profile_jump_and_swept_mass(dim):
    gamma, t = 5 / 3, 0.05
    R = float(sedov.shock_radius(t, dimension=dim, gamma=gamma))
    p = sedov.profile(np.array([0.999999 * R, 1.000001 * R]), t, dimension=dim, gamma=gamma)
    assert p["rho"][0] == pytest.approx((gamma + 1) / (gamma - 1), rel=1e-4)   # strong-shock jump
    assert p["rho"][1] == 1.0
    assert p["v"][0] == pytest.approx(2 / (gamma + 1) * 2 * R / ((dim + 2) * t), rel=1e-4)
    # all the gas swept up by the shock is inside it
    r = np.linspace(0.0, R, 200001)[1:-1]
    shell = 2 * np.pi * r if dim == 2 else 4 * np.pi * r**2
    mass = np.trapezoid(sedov.profile(r, t, dimension=dim, gamma=gamma)["rho"] * shell, r)
    swept = np.pi * R**2 if dim == 2 else 4 / 3 * np.pi * R**3
    assert mass == pytest.approx(swept, rel=2e-3)


# ---------------------------------------------------------------------------
# Scenes
# ---------------------------------------------------------------------------

def test_sedov_scene_deposits_the_energy_kernel_weighted():
    sc = scenes.sedov(n=32, dimension=3)
    background = sc.meta["p0"] / ((sc.gamma - 1) * sc.meta["rho"])
    assert np.sum(sc.mass * (sc.u - background)) == pytest.approx(1.0, rel=1e-12)
    assert 30 <= sc.meta["n_deposit"] <= 80
    assert sc.meta["pressure_ratio"] >= 1e5


def test_noh_and_blob_scenes():
    noh = scenes.noh(n=20, dimension=2)
    r = np.linalg.norm(noh.x[:, :2], axis=1)
    vr = np.sum(noh.v[:, :2] * noh.x[:, :2], axis=1) / np.maximum(r, 1e-12)
    assert r.max() < 1.0 and np.allclose(vr[r > 0], -1.0)
    assert noh.meta["rho_post"] == pytest.approx(16.0)
    assert scenes.noh(n=8, dimension=3).meta["rho_post"] == pytest.approx(64.0)
    blob = scenes.blob(n=32, dimension=3)
    assert np.linalg.norm(blob.x, axis=1).max() < 0.25
    assert blob.meta["front_speed"] == pytest.approx(3 * np.sqrt(5 / 3))


def test_graded_disc_spans_three_decades():
    sc = scenes.graded_disc(per_ring=32)
    assert sc.meta["h_ratio"] > 900
    assert np.allclose(sc.pressure, 1.0)


# ---------------------------------------------------------------------------
# Runs (reduced size)
# ---------------------------------------------------------------------------

@pytest.fixture(scope="module")
def out(tmp_path_factory):
    return str(tmp_path_factory.mktemp("extremes"))


def no_nan(rec):
    """A record either finished with finite numbers or stopped with a LAMMPS error
    that names an atom, a step or the setting to change; never a silent NaN."""
    if rec.outcome == "failed":
        assert rec.error and rec.error.startswith("ERROR"), rec
        assert "non-finite values in the output" not in rec.why
    else:
        assert all(np.isfinite(v) for v in rec.numbers().values() if isinstance(v, float)), rec


@pytest.mark.parametrize("scheme,extra", [("ssph", ""), ("disph", "exponent 0.1")])
def test_sedov_2d_shock_radius(out, scheme, extra):
    rec = extremes.sedov_case(2, 64, scheme, extra, out)
    print(rec)
    no_nan(rec)
    assert rec.outcome == "accurate"
    assert abs(rec.radius_error) < 0.05
    assert rec.energy_error < 1e-2


def test_sedov_3d_shock_radius(out):
    """DISPH with the energy exponent chosen from the scene (exponent auto 100, the
    strong-shock path of doc/stability.md: k = 0.21 here), 32000 particles (SSPH
    gives the same radius to ~1 %, see doc/stability.md).  The density peak sits
    about a smoothing length behind the exact radius (R_smooth, the peak of the
    exact profile smoothed with the kernel at the particles' h, is 3-4 % short at
    this size); against R_smooth the shock is within 1.5 %."""
    rec = extremes.sedov_case(3, 32, "disph", "exponent auto 100", out)
    print(rec)
    no_nan(rec)
    assert abs(rec.radius_error) < 0.05
    assert abs(rec.radius_error_smoothed) < 0.015
    assert -0.05 < rec.estimator_bias < -0.02
    assert rec.l1_rho_smoothed < 0.1
    assert rec.internal_rho_max < 3.0


@pytest.mark.parametrize("dim,n", [(2, 64)])
def test_sedov_plain_disph_fails_clearly(out, dim, n):
    """DISPH with exponent 1 at a pressure ratio of 1e8: the cold particles' volume
    elements collapse; either the run ends with a message naming the atom and the
    step, or the damage is measured (it is not silently accurate)."""
    rec = extremes.sedov_case(dim, n, "disph", "", out)
    print(rec)
    no_nan(rec)
    if rec.outcome == "failed":
        assert re.search(r"atom \d+ .* at step \d+", rec.why), rec.why
    else:
        assert rec.internal_rho_max > 10.0


@pytest.mark.parametrize("scheme", ["ssph", "disph"])
def test_noh_2d_post_shock_density(out, scheme):
    rec = extremes.noh_case(2, 48, scheme, "", out)
    print(rec)
    no_nan(rec)
    assert abs(rec.post_rho_error) < 0.10
    assert rec.centre_u_error > 0.2      # wall heating is there, and reported


def test_contact_at_density_ratio_1000(out):
    disph = extremes.contact_case(32, 1000, "mass", "disph", out, t_end=0.2)
    ssph = extremes.contact_case(32, 1000, "mass", "ssph", out, t_end=0.2)
    print(disph, ssph)
    no_nan(disph)
    no_nan(ssph)
    assert disph.blip0 < 1e-2
    assert ssph.blip0 > 1.0
    assert disph.corner_retention > 0.9
    for rec in (disph, ssph):
        assert 0 < rec.dt_min <= rec.dt_first * 1.01


def test_vacuum_expansion(out):
    for scheme in ("ssph", "disph"):
        rec = extremes.blob_case(2, 64, scheme, out, t_end=0.3, fix_h_extra="hmax 0.3")
        print(rec)
        no_nan(rec)
        assert rec.front <= 1.0
        assert rec.energy_error < 1e-2
        assert rec.p_min > 0.0
    # (with the default keywords the limit grows with h: test_ghost_cutoff.py)


@pytest.mark.parametrize("scheme", ["ssph", "disph"])
def test_vacuum_expansion_with_overflow_clamp_to_t1(out, scheme):
    """overflow clamp: the outermost particles keep h = hmax once they would need
    more; the expansion runs to t = 1 (the box holds the front), conserving energy,
    with the held particles counted and warned once per run."""
    rec = extremes.blob_case(2, 64, scheme, out, t_end=1.0, fix_h_extra="hmax 0.3 overflow clamp",
                             tag="hmax 0.3 overflow clamp, to t = 1", length=extremes.BLOB_LONG_BOX)
    print(rec)
    no_nan(rec)
    assert rec.outcome == "accurate", rec.why
    assert rec.front <= 1.0 and rec.energy_error < 1e-2
    assert 0 < rec.clamped_max < rec.N // 2
    assert rec.neighbors >= 10
    assert any(re.match(r"Fix disph/h: \d+ particles need a smoothing length above the limit 0.3 at step \d+ "
                        r"\(the largest about \S+\): held at the limit", w) for w in rec.warnings), rec
    assert any(re.match(r"Fix disph/h: \d+ particle-steps were held at the smoothing-length limit", w)
               for w in rec.warnings), rec


def test_vacuum_expansion_with_clamp_but_no_hmax_holds_nobody(out):
    """overflow clamp without hmax: the limit grows with the smoothing lengths, so
    no particle is ever held at it and the expanding gas stays resolved to t = 1
    (with a fixed limit of 1.25 x h0 every particle ended with no neighbors)."""
    rec = extremes.blob_case(2, 64, "disph", out, t_end=1.0, fix_h_extra="overflow clamp",
                             tag="overflow clamp, to t = 1", length=extremes.BLOB_LONG_BOX)
    print(rec)
    no_nan(rec)
    assert rec.outcome == "accurate", rec.why
    assert rec.energy_error < 1e-2
    assert rec.clamped_max == 0
    assert rec.neighbors >= 10    # measured 18 (NNGB 20)


def test_ill_conditioned_disph_volume_element_warns(out):
    """kappa = 1/(n dV) (1 in equal-mass SSPH): at the Sedov energy deposit the
    cold particles next to the hot ones get kappa ~1e6 in DISPH: one warning with
    their count (the count of the dump), naming the remedy; exponent 0.1 and a
    uniform gas stay near 1 and do not warn."""
    from sphdi import analysis

    blast = scenes.sedov(n=32, dimension=2)
    uniform = scenes.uniform(n=32, dimension=2, lattice_kind="hex", jitter=0.1, seed=5)
    for scene, extra, warns in ((blast, "", True), (blast, "exponent 0.1", False), (uniform, "", False)):
        case = extremes.run_steps(scene, "disph", 0, os.path.join(out, "runs", f"kappa_{scene.meta['name']}{extra.replace(' ', '')}"),
                                  pair_extra=extra, fix_h_extra="hmax 0.15")
        s0 = case.snapshots[0]
        kappa = s0["c_rho"] / (analysis.mass_by_type(scene)[s0["type"].astype(int)] * s0["c_st[2]"])
        assert case.fix_h["kappa"][0] == pytest.approx(kappa.max(), rel=1e-6)
        found = [w for w in case.warnings if "kappamax" in w]
        if not warns:
            assert kappa.max() < 3 and not found, found
            continue
        above = int(np.sum(kappa > 100))
        assert above > 0 and kappa.max() > 1e5
        assert any(re.search(rf"WARNING: Fix disph/h: {above} particles have a DISPH volume element with "
                             r"1/\(n dV\) up to \S+ > kappamax = 100 at step 0 \(cold particles next to hot "
                             r"ones\); use pair_style disph disph exponent auto 100 \(or exponent 0.1, or ssph\)", w) for w in found), found


def test_pairing_instability(out):
    """NNGB 200 in 3-D: the cubic spline with its exact gradient pairs, the TC92
    gradient (the default) does not (Wendland C2 does not either: doc/stability.md)."""
    exact = extremes.nngb_case(12, 200, "cubic", "exact", out)
    tc92 = extremes.nngb_case(12, 200, "cubic", "", out)
    print(exact, tc92)
    for rec in (exact, tc92):
        no_nan(rec)
    assert exact.paired > 0.3
    assert tc92.paired < 0.05


def test_three_decades_of_h(out):
    rec = extremes.graded_case(64, "disph", out)
    print(rec)
    no_nan(rec)
    assert rec.h_ratio > 500
    assert rec.v_rms_middle < 0.05
    assert rec.p_error_middle < 0.05


@pytest.mark.parametrize("scheme", ["ssph", "disph"])
def test_settled_glass_stays_at_rest(out, scheme):
    rec = extremes.longrun_case(2, 32, 1000, scheme, out)
    print(rec)
    no_nan(rec)
    assert rec.energy_error < 1e-5
    assert rec.v_rms < 0.01


def test_time_step_beyond_cfl_fails_clearly(out):
    ok = extremes.timestep_case(1, "disph", out)
    big = extremes.timestep_case(5, "disph", out)
    print(ok, big)
    no_nan(ok)
    no_nan(big)
    assert ok.outcome == "accurate"
    if big.outcome == "failed":
        assert re.search(r"atom \d+ .* at step \d+", big.why), big.why


@pytest.mark.parametrize("exponent10", [-200, 200])
def test_disph_is_scale_free_over_the_float_range(out, exponent10):
    """u x 1e-200 or 1e200: the same run in units of the sound speed as at u = 1."""
    ref = extremes.scale_case(0, "disph", out)
    rec = extremes.scale_case(exponent10, "disph", out)
    no_nan(rec)
    assert rec.outcome == "accurate", rec.why
    assert rec.v_rms == pytest.approx(ref.v_rms, rel=1e-6)


PAGE = os.path.join(os.path.dirname(__file__), "..", "..", "doc", "stability.md")


def _page_copy(tmp_path):
    """doc/stability.md and its records, copied to tmp_path."""
    page = tmp_path / "stability.md"
    shutil.copyfile(PAGE, page)
    shutil.copyfile(extremes.records_path(PAGE), extremes.records_path(str(page)))
    return page


def test_table_and_command_line(tmp_path):
    """python -m sphdi extremes fills the page's table with one row per case,
    keeps the prose around it and writes the records beside it."""
    doc = _page_copy(tmp_path)
    assert extremes.main(["--quick", "--only", "long", "--out", str(tmp_path / "out"), "--doc", str(doc)]) == 0
    text = doc.read_text()
    assert "| test | scheme | parameter | N | outcome | measured | steps | wall (s) |" in text
    assert len(re.findall(r"^\| long run \| (ssph|disph) \|", text, flags=re.M)) == 2
    assert "## Protections and advice" in text and "**Sedov-Taylor**" in text
    size, records, _ = extremes.load_records(extremes.records_path(str(doc)))
    assert size == "quick" and [r.test for r in records] == ["long run", "long run"]


def test_merge_keeps_the_other_tests_records(tmp_path):
    """python -m sphdi extremes --only TEST --merge: the rows of the other tests
    are those of the page's records, kept as they were; the rerun test's rows are
    replaced; --rewrite gives the same page from the records."""
    from sphdi.__main__ import main as sphdi_main

    page = _page_copy(tmp_path)
    text = page.read_text()
    rows = lambda t, test: [line for line in t.splitlines() if line.startswith(f"| {test} | ") and "| N |" not in line]
    assert sphdi_main(["extremes", "--quick", "--only", "long", "--merge", "--out", str(tmp_path / "out"),
                       "--doc", str(page)]) == 0
    new = page.read_text()
    for test in ("sedov", "noh", "contact", "vacuum", "resolution", "time step", "energy scale"):
        assert rows(new, test) == rows(text, test) and rows(new, test), test
    assert len(re.findall(r"^\| long run \| (ssph|disph) \| 2-D glass", new, flags=re.M)) == 2
    assert "3-D glass" not in "".join(rows(new, "long run"))
    assert "Size *quick* (`python -m sphdi extremes --quick`)" in new
    page.write_text(text)
    assert sphdi_main(["extremes", "--rewrite", "--out", str(tmp_path / "out"), "--doc", str(page)]) == 0
    assert page.read_text() == new


def test_records_round_trip_and_merge(tmp_path, monkeypatch):
    """The page's records (one dataclass per kind of case) written to records.json
    and read back are the same records, of the same kinds, and give the page's table
    to the letter; --merge of a rerun of one test (run_all replaced: it returns that
    test's records as they were, no LAMMPS run) rewrites the page unchanged."""
    from sphdi import records, tables

    (tmp_path / "doc").mkdir()
    page = _page_copy(tmp_path / "doc")      # the page's figure links name out/extremes beside doc/
    monkeypatch.chdir(tmp_path)
    text = page.read_text()
    size, recs, figs = extremes.load_records(extremes.records_path(str(page)))
    kinds = {type(r) for r in recs}
    assert kinds == {records.Sedov, records.Noh, records.Contact, records.Vacuum, records.Pairing, records.Graded,
                     records.LongRun, records.TimeStep, records.Scale}
    block = text.split(extremes.BLOCK_BEGIN.format("table"))[1].split(extremes.BLOCK_END.format("table"))[0]
    assert tables.envelope_table(recs) == block.strip()
    # every measured number of the table is a field of the record
    contact = next(r for r in recs if isinstance(r, records.Contact) and r.outcome != "failed")
    assert contact.numbers()[f"blip t={contact.t_end:g}"] == contact.blip_end
    saved = tmp_path / "out" / "extremes" / "records.json"
    extremes.save_records(str(saved), size, recs, figs)
    assert extremes.load_records(str(saved)) == (size, recs, figs)

    rerun = [r for r in recs if r.test == "energy scale"]
    monkeypatch.setattr(extremes, "run_all", lambda size, out, only, cache=None: (rerun, {}))
    assert extremes.main(["--only", "scale", "--merge", "--out", "out/extremes", "--doc", str(page)]) == 0
    assert page.read_text() == text
    assert extremes.load_records(str(saved)) == (size, recs, figs)
    # without records beside the page there is nothing to merge into
    os.remove(extremes.records_path(str(page)))
    with pytest.raises(SystemExit):
        extremes.main(["--only", "scale", "--merge", "--out", "out/extremes", "--doc", str(page)])
