"""Tests of sphdi.analysis: exact Riemann solver, error norms, KH and square metrics."""

import os

import numpy as np
import pytest

from sphdi import analysis, scenes

REFERENCE = os.path.join(os.environ.get("SPHDI_SHARED", "/work/shared"), "reference",
                         "mcnally2012_kh_mode_amplitude.txt")

# Toro (2009) Table 4.1 initial states (rho_l, u_l, p_l, rho_r, u_r, p_r) and
# Table 4.3 star values (p*, u*, rho*_L, rho*_R), gamma = 1.4.
TORO = {
    1: ((1.0, 0.0, 1.0, 0.125, 0.0, 0.1), (0.30313, 0.92745, 0.42632, 0.26557)),
    2: ((1.0, -2.0, 0.4, 1.0, 2.0, 0.4), (0.00189, 0.00000, 0.02185, 0.02185)),
    3: ((1.0, 0.0, 1000.0, 1.0, 0.0, 0.01), (460.894, 19.5975, 0.57506, 5.99924)),
    4: ((1.0, 0.0, 0.01, 1.0, 0.0, 100.0), (46.0950, -6.19633, 5.99242, 0.57511)),
    5: ((5.99924, 19.5975, 460.894, 5.99242, -6.19633, 46.0950), (1691.64, 8.68975, 14.2823, 31.0426)),
}


def _solve(test, x, t, x0=0.0, gamma=1.4):
    rl, ul, pl, rr, ur, pr = TORO[test][0]
    return analysis.exact_riemann(rl, pl, ul, rr, pr, ur, gamma, x, t, x0=x0)


def _half_unit(value):
    """Half a unit in the last digit of a published value (tolerance)."""
    text = f"{value}"
    digits = len(text.split(".")[1]) if "." in text else 0
    return 0.5 * 10.0 ** (-digits) + 1e-12


def test_sod_star_values():
    sol = _solve(1, np.linspace(-0.5, 0.5, 11), 0.2)
    assert sol["p_star"] == pytest.approx(0.30313, abs=1e-4)
    assert sol["u_star"] == pytest.approx(0.92745, abs=1e-4)
    assert sol["rho_star_l"] == pytest.approx(0.42632, abs=1e-4)
    assert sol["rho_star_r"] == pytest.approx(0.26557, abs=1e-4)
    assert (sol["left_wave"], sol["right_wave"]) == ("rarefaction", "shock")


@pytest.mark.parametrize("test", [2, 3, 4, 5])
def test_toro_star_values(test):
    sol = _solve(test, np.zeros(1), 0.01)
    for key, ref in zip(("p_star", "u_star", "rho_star_l", "rho_star_r"), TORO[test][1]):
        tol = max(_half_unit(ref), 1e-5 * abs(ref))
        assert sol[key] == pytest.approx(ref, abs=tol), key


@pytest.mark.parametrize("test,gamma,t", [(1, 1.4, 0.2), (1, 5.0 / 3.0, 0.2), (2, 1.4, 0.15),
                                          (3, 1.4, 0.012), (4, 1.4, 0.035), (5, 1.4, 0.035)])
def test_exact_solution_conserves(test, gamma, t):
    """Mass, momentum and energy over [x0-1, x0+1] equal their initial values
    (all waves stay inside the interval at these times)."""
    x0 = 0.3
    x = np.linspace(x0 - 1.0, x0 + 1.0, 400001)
    init = _solve(test, x, 0.0, x0, gamma)
    sol = _solve(test, x, t, x0, gamma)
    for name in ("x_shock_l", "x_head_l", "x_shock_r", "x_head_r"):
        if np.isfinite(sol[name]):
            assert x0 - 1.0 < sol[name] < x0 + 1.0

    def densities(s):
        return s["rho"], s["rho"] * s["u"], s["p"] / (gamma - 1.0) + 0.5 * s["rho"] * s["u"] ** 2

    def integrals(s):
        return np.array([np.trapezoid(q, x) for q in densities(s)])

    # Fluxes through the (undisturbed) ends change momentum and energy: add them.
    rl, ul, pl, rr, ur, pr = TORO[test][0]
    el = pl / (gamma - 1.0) + 0.5 * rl * ul**2
    er = pr / (gamma - 1.0) + 0.5 * rr * ur**2
    flux_in = np.array([rl * ul - rr * ur,
                        (rl * ul**2 + pl) - (rr * ur**2 + pr),
                        ul * (el + pl) - ur * (er + pr)])
    expected = integrals(init) + t * flux_in
    scale = np.array([np.trapezoid(np.abs(q), x) for q in densities(sol)])
    assert np.all(np.abs(integrals(sol) - expected) <= 1e-3 * scale)


def test_exact_solution_gamma_five_thirds_is_consistent():
    """gamma = 5/3 Sod: star states on both sides of the contact, monotone fan,
    undisturbed states far from x0."""
    g = 5.0 / 3.0
    x = np.linspace(-0.5, 0.5, 2001)
    sol = analysis.exact_riemann(1.0, 1.0, 0.0, 0.125, 0.1, 0.0, g, x, 0.2)
    assert 0.1 < sol["p_star"] < 1.0
    fan = (x > sol["x_head_l"]) & (x < sol["x_tail_l"])
    assert np.all(np.diff(sol["rho"][fan]) < 0)
    assert sol["rho"][0] == 1.0 and sol["rho"][-1] == 0.125
    # p and u continuous at the fan tail and across the contact.
    tail = np.argmin(np.abs(x - sol["x_tail_l"]))
    assert sol["p"][tail] == pytest.approx(sol["p_star"], rel=2e-2)
    contact = np.searchsorted(x, sol["x_contact"])
    for k in (contact - 1, contact):
        assert sol["u"][k] == pytest.approx(sol["u_star"]) and sol["p"][k] == pytest.approx(sol["p_star"])
    assert sol["rho"][contact - 1] == pytest.approx(sol["rho_star_l"])
    assert sol["rho"][contact] == pytest.approx(sol["rho_star_r"])


def test_vacuum_raises():
    with pytest.raises(ValueError):
        analysis.exact_riemann(1.0, 0.4, -5.0, 1.0, 0.4, 5.0, 1.4, np.zeros(3), 0.1)


def test_l1_error_and_contact_blip():
    xe = np.linspace(0.0, 1.0, 5001)
    sol = analysis.exact_riemann(1.0, 1.0, 0.0, 0.125, 0.1, 0.0, 1.4, xe, 0.2, x0=0.5)
    xp = np.random.default_rng(1).uniform(0.0, 1.0, 2000)
    exact_at_p = np.interp(xp, xe, sol["rho"])
    assert analysis.l1_error(xp, exact_at_p, xe, sol["rho"], window=(0.1, 0.9)) == pytest.approx(0.0, abs=1e-14)
    assert analysis.l1_error(xp, exact_at_p + 0.01, xe, sol["rho"]) == pytest.approx(0.01)
    p_particles = np.interp(xp, xe, sol["p"])
    assert analysis.contact_blip(xp, p_particles, 0.2, sol, 0.05) == pytest.approx(0.0, abs=1e-12)
    near = np.abs(xp - sol["x_contact"]) < 0.01
    p_particles[near] *= 1.1
    params = dict(rho_l=1.0, p_l=1.0, u_l=0.0, rho_r=0.125, p_r=0.1, u_r=0.0, gamma=1.4, x0=0.5)
    assert analysis.contact_blip(xp, p_particles, 0.2, params, 0.05) == pytest.approx(0.1)


def test_sod_tube_exact_mirror():
    scene = scenes.sod(n_left=16, dimension=2, lattice_kind="cubic")
    x = np.linspace(-1.0, 0.999, 1000)
    sol = analysis.sod_tube_exact(x, 0.2, scene.meta)
    np.testing.assert_allclose(sol["rho"], analysis.sod_tube_exact(-x, 0.2, scene.meta)["rho"])
    assert sol["valid_until"] > 0.25
    right = analysis.exact_riemann(scene.meta["left"]["rho"], 1.0, 0.0, scene.meta["right"]["rho"], 0.1, 0.0,
                                   1.4, x[x >= 0], 0.2, x0=0.5)
    np.testing.assert_allclose(sol["p"][x >= 0], right["p"])
    assert np.all(sol["u"][x < 0] <= 0) and np.all(sol["u"][x >= 0] >= 0)
    with pytest.raises(ValueError):
        analysis.sod_tube_exact(x, 0.5, scene.meta)


def test_observed_order():
    res = np.array([32, 64, 128, 256])
    assert analysis.observed_order(res, 3.0 * res**-1.5) == pytest.approx(1.5)


def test_kh_timescale():
    # The sharp 4:1 setup: rho 4 / 1, lambda 0.5, dv = 1 -> tau = 5 * 0.5 / 2.
    assert analysis.kh_timescale(4.0, 1.0, 0.5, 1.0) == pytest.approx(1.25)


def test_kh_mcnally_initial_amplitude():
    scene = scenes.kelvin_helmholtz("mcnally", n=64)
    vol = scene.mass / scene.rho
    m0 = analysis.kh_mode_amplitude_mcnally(scene.x[:, 0], scene.x[:, 1], scene.v[:, 1], vol)
    assert m0 == pytest.approx(0.01, rel=0.05)
    general = analysis.kh_mode_amplitude(scene.x[:, 0], scene.x[:, 1], scene.v[:, 1], vol,
                                         0.5, (0.25, 0.75), (1.0, 1.0))
    assert general == pytest.approx(m0, rel=1e-12)
    # Shifted box origin: wrapping makes the result independent of it.
    shifted = analysis.kh_mode_amplitude_mcnally(scene.x[:, 0] + 1.0, scene.x[:, 1] - 1.0, scene.v[:, 1], vol)
    assert shifted == pytest.approx(m0, rel=1e-12)


def test_kh_mode_amplitude_seed_is_linear_in_vy():
    scene = scenes.kelvin_helmholtz("seed", n=32, lattice_kind="cubic")
    vol = scene.mass / scene.rho
    args = (scene.x[:, 0], scene.x[:, 1])
    m = analysis.kh_mode_amplitude(*args, scene.v[:, 1], vol, 0.5, (0.25, 0.75))
    m2 = analysis.kh_mode_amplitude(*args, 2.0 * scene.v[:, 1], vol, 0.5, (0.25, 0.75))
    assert 0.0 < m < 0.025
    assert m2 == pytest.approx(2.0 * m)


def test_mcnally_reference_io_and_deviation(tmp_path):
    path = tmp_path / "ref.txt"
    path.write_text("# header\n# t M\n0.0 0.01\n0.5 0.0105\n1.0 0.0475\n1.5 0.148\n")
    t_ref, m_ref = analysis.load_mcnally_reference(path)
    np.testing.assert_allclose(t_ref, [0.0, 0.5, 1.0, 1.5])
    t_run = np.linspace(0.0, 1.6, 161)
    m_run = np.interp(t_run, t_ref, m_ref)
    assert analysis.mcnally_deviation(t_run, m_run, t_ref, m_ref) == pytest.approx(0.0, abs=1e-12)
    assert analysis.mcnally_deviation(t_run, 1.1 * m_run, t_ref, m_ref) == pytest.approx(0.1)
    with pytest.raises(ValueError):
        analysis.mcnally_deviation(t_run[:50], m_run[:50], t_ref, m_ref)


@pytest.mark.skipif(not os.path.exists(REFERENCE), reason="shared reference table not available")
def test_mcnally_reference_table():
    t_ref, m_ref = analysis.load_mcnally_reference(REFERENCE)
    assert len(t_ref) == 16 and t_ref[0] == 0.0 and m_ref[0] == pytest.approx(0.01)
    assert np.all(np.diff(t_ref) > 0)


def test_square_metrics_initial_and_perturbed():
    scene = scenes.square(n=32, lattice_kind="cubic")
    x, y = scene.x[:, 0], scene.x[:, 1]
    inner = scene.type == 1
    met = analysis.square_metrics(x, y, x, y, inner, scene.pressure, scene.v[:, :2])
    assert met["inside_fraction"] == 1.0
    assert met["corner_retention"] == 1.0
    assert met["outer_intruders"] == 0
    assert met["v_rms"] == 0.0
    assert met["p_l1"] == pytest.approx(0.0, abs=1e-12)
    # A whole-box periodic translation by one box length changes nothing.
    same = analysis.square_metrics(x, y, x + 1.0, y - 1.0, inner, scene.pressure, scene.v[:, :2])
    assert same["inside_fraction"] == 1.0 and same["corner_retention"] == 1.0
    # Rounding the square: pull corner particles towards the centre, push a
    # layer of outer particles in.
    r = np.hypot(x - 0.5, y - 0.5)
    xn, yn = x.copy(), y.copy()
    squash = inner & (r > 0.3)
    xn[squash] = 0.5 + (x[squash] - 0.5) * 0.8
    yn[squash] = 0.5 + (y[squash] - 0.5) * 0.8
    intruders = ~inner & (np.abs(x - 0.5) < 0.27) & (np.abs(y - 0.5) < 0.2)
    xn[intruders] = 0.5 + (x[intruders] - 0.5) * 0.9
    met = analysis.square_metrics(x, y, xn, yn, inner, 2.5 + 0.1 * inner, scene.v[:, :2])
    assert met["inside_fraction"] == 1.0
    assert met["corner_retention"] < 0.5
    assert met["outer_intruders"] == np.count_nonzero(intruders)
    assert met["p_l1"] == pytest.approx(0.1 * np.mean(inner))


def test_energy_error_and_change_of_a_thermo_series():
    """energy_error: the largest |E(t) - E(0)| / E(0) over the run; energy_change:
    the signed (E_end - E_0) / |E_0| of the standard tests' tables; NaN without a series."""
    thermo = {"etotal": np.array([2.0, 2.5, 1.5])}
    assert analysis.energy_error(thermo) == 0.25
    assert analysis.energy_change(thermo) == -0.25
    assert analysis.energy_change({"etotal": np.array([-4.0, -3.0])}) == 0.25
    assert np.isnan(analysis.energy_change({"etotal": np.array([1.0])}))
    assert np.isnan(analysis.energy_change({})) and np.isnan(analysis.energy_error({}))


def test_smoothed_radial_is_the_kernel_convolution():
    """smoothed_radial: the cubic-spline convolution of a radial profile.  A ball
    of radius 0.15 seen from its centre with h = 0.1 holds the kernel's mass
    inside 0.15 (the 1-D radial integral); deep inside and far outside the
    ball the value is 1 and 0.  Applied to the exact 3-D Sedov density, the peak
    of the smoothed profile sits about one smoothing length behind the shock (the
    bias of a density-peak radius) for h much smaller than the shell (h/R 0.013
    and 0.007: the shift scales with h)."""
    from sphdi import sph
    from sphdi.exact import sedov

    r = np.linspace(0.0, 0.2, 20001)
    kernel = 4.0 * np.pi * r**2 * sph.cubic_sigma(3) / 0.1**3 * sph.cubic_w(r / 0.1)
    inside = np.trapezoid(kernel * (r < 0.15), r)
    ball = analysis.smoothed_radial(lambda x: (x < 0.15).astype(float), np.array([0.0, 0.6, 1.0]),
                                    np.array([0.1, 0.02, 0.02]), 3)
    assert ball[0] == pytest.approx(inside, abs=2e-3) and 0.9 < inside < 0.99
    assert ball[1] == 0.0 and ball[2] == 0.0
    assert analysis.smoothed_radial(lambda x: (x < 0.5).astype(float), np.array([0.2]), np.array([0.05]),
                                    2)[0] == pytest.approx(1.0)
    t = float(sedov.shock_time(0.3))
    centres = np.linspace(0.285, 0.305, 201)
    for h in (0.004, 0.002):
        rho = analysis.smoothed_radial(lambda x: sedov.profile(x, t)["rho"], centres, np.full(len(centres), h), 3)
        shift = (centres[np.argmax(rho)] - 0.3) / h
        assert -1.4 < shift < -0.8


def test_shocked_radius_of_a_hot_ball():
    """shocked_radius: the ambient ball holding the mass hotter than u_post / 2;
    a cubic lattice (spacing 1/40) hot inside r = 0.3 gives 0.3 to a tenth of a
    spacing, and the cold particles ahead do not count."""
    g = (np.arange(40) + 0.5) / 40 - 0.5
    x = np.stack(np.meshgrid(g, g, g, indexing="ij"), axis=-1).reshape(-1, 3)
    r = np.linalg.norm(x, axis=1)
    u = np.where(r < 0.3, 2.0 + 10.0 * (0.3 - r), 1e-6)
    mass = 1.0 / len(x)
    assert analysis.shocked_radius(u, mass, 2.0, 1.0, 3) == pytest.approx(0.3, abs=0.1 / 40)
    assert analysis.shocked_radius(u, mass, 1e3, 1.0, 3) == 0.0


def test_detached_fraction_counts_particles_inside_the_other_phase():
    """detached_fraction: no particle of the sharp 4:1 KH layers on square lattices
    is detached (a flat interface keeps about half the own-phase neighbors); ten
    dense particles moved far apart into the sparse layer are ten detached, out of
    one row of both phases along the two interfaces (2 (32 + 64))."""
    scene = scenes.kelvin_helmholtz("seed", n=32, dimension=2, lattice_kind="cubic")
    data = dict(x=scene.x.copy(), v=scene.v, rho=scene.rho, u=scene.u, type=scene.type, mass=scene.mass)
    assert analysis.detached_fraction(data, scene) == 0.0
    moved = np.flatnonzero(scene.type == 1)[::97][:10]
    data["x"][moved, 0] = 0.1 * np.arange(10) + 0.01
    data["x"][moved, 1] = 0.1
    assert analysis.detached_fraction(data, scene) == pytest.approx(10 / (2 * (32 + 64)))
