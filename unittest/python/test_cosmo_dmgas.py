"""Dark matter and gas in one expanding box: pair disph and fix disph/h on the gas
group only, gravity (grav/long + PPPM) on all, fix disph/cosmo integrating both.

Astrophysical units (units lj read as Mpc, 1e10 Msun, km/s), H0 = 100, G = 43.00917.
Gas (type 1) on a simple cubic grid offset by half a cell from the dark-matter grid
(type 2), the masses split Omega_b : Omega_m - Omega_b. What must hold: a uniform box
stays uniform and the gas cools on the adiabat to round-off, on 1 and 2 MPI ranks; the
gas feels the gravity of the dark matter with the amplitude of two-fluid linear theory;
inputs that would put dark matter into the SPH sums stop with errors naming the type
and the group; a dark-matter box grows as linear theory, that of the continuum for the
largest modes and that of its particle lattice (which converges to the continuum as
the spacing squared) for every linear mode."""
import math

import numpy as np
import pytest

from cosmo_boxes import box_fixtures
from mpi_run import lmp_mpi, read_last_dump

H0, G = 100.0, 43.00917
GAMMA = 5.0 / 3.0
Z_BEGIN = 99.0
U_BEGIN = 1.0            # physical specific energy of the gas at z = 99, (km/s)^2 (about 100 K)
BARYON_FRACTION = 0.16   # Omega_b / Omega_m


def mixed_box(n=(8, 8, 8), spacing=1.25, omega_m=1.0):
    """Commands that create n gas and n dark-matter particles, the gas grid shifted by half a
    cell along every axis, masses of a mean density omega_m rho_crit."""
    box = [k * spacing for k in n]
    rho_crit = 3.0 * H0 ** 2 / (8.0 * math.pi * G)
    cell_mass = omega_m * rho_crit * spacing ** 3
    a0 = 1.0 / (1.0 + Z_BEGIN)
    gas_mass = BARYON_FRACTION * cell_mass
    esph = gas_mass * U_BEGIN * a0 ** (3 * (GAMMA - 1))    # comoving energy m u_c
    return f"""
units lj
atom_style hybrid sph charge
atom_modify map array
boundary p p p
region box block 0 {box[0]!r} 0 {box[1]!r} 0 {box[2]!r} units box
create_box 2 box
lattice sc {spacing ** -3!r} origin 0.5 0.5 0.5
create_atoms 1 box
lattice sc {spacing ** -3!r} origin 0 0 0
create_atoms 2 box
mass 1 {gas_mass!r}
mass 2 {(1.0 - BARYON_FRACTION) * cell_mass!r}
set type 1 sph/e {esph!r}
group gas type 1
group dm type 2
"""


FORCES = f"""
pair_style hybrid/overlay disph viscosity 1.0 2.0 grav/long {G} {{soft}} 3.0
pair_coeff * * grav/long
pair_coeff 1 1 disph {GAMMA!r}
pair_modify table 0
kspace_style pppm 1.0e-4
kspace_modify mesh {{mesh}}
fix h gas disph/h 50
"""


def uniform_script(omega_m=1.0, omega_lambda=0.0):
    return mixed_box(omega_m=omega_m) + FORCES.format(mesh="16 16 16", soft=0.1) + f"""
fix cosmo all disph/cosmo H0 {H0} omega_m {omega_m} omega_lambda {omega_lambda} begin z {Z_BEGIN} end z 0 dlna 0.02
compute e gas property/atom esph
compute esum gas reduce sum c_e
fix series all print 5 "$(time:%.17g) $(f_cosmo[1]:%.17g) $(c_esum:%.17g)" file series.txt screen no
run 0 post no
write_dump all custom start.dump id type x y z vx vy vz c_e modify format float %.17g
run 1000
write_dump all custom end.dump id type x y z vx vy vz c_e modify format float %.17g
print "FINAL $(time:%.17g) $(f_cosmo[1]:%.17g) $(step)"
"""


eds, eds_2ranks, lcdm = box_fixtures(uniform_script, prefix="mix_")


@pytest.mark.parametrize("model", ["eds", "lcdm"])
def test_uniform_gas_and_dark_matter_stay_uniform_and_the_gas_cools_adiabatically(model, request):
    res = request.getfixturevalue(model)
    assert res["a"] == pytest.approx(1.0, rel=1e-12)
    start, end = res["start"], res["end"]
    assert np.count_nonzero(start["type"] == 2) == 512 and np.count_nonzero(start["type"] == 1) == 512
    dx = np.max(np.abs(np.stack([end[k] - start[k] for k in "xyz"])))
    assert dx < 1e-10 * 1.25, f"the grids moved by {dx}"
    # dark matter has no internal energy, and none is given to it
    assert np.all(end["c_e"][end["type"] == 2] == 0.0)
    gas = start["type"] == 1
    np.testing.assert_allclose(end["c_e"][gas], start["c_e"][gas], rtol=1e-8)
    a, esum = res["series"][:, 1], res["series"][:, 2]
    u_phys = esum / esum[0] * U_BEGIN * (a / a[0]) ** (-3 * (GAMMA - 1))
    np.testing.assert_allclose(u_phys, U_BEGIN * (a / a[0]) ** (-3 * (GAMMA - 1)), rtol=1e-8)
    # fix disph/h counts the gas only (its statistics are per gas particle)
    assert "80 neighbor-list entries" in res["log"]


def test_mixed_box_one_and_two_ranks_agree(eds, eds_2ranks):
    assert eds_2ranks["steps"] == eds["steps"] == 231
    np.testing.assert_allclose(eds_2ranks["series"], eds["series"], rtol=1e-13)
    for k in ("x", "y", "z", "c_e"):
        np.testing.assert_allclose(eds_2ranks["end"][k], eds["end"][k], rtol=1e-13, atol=1e-12)


WAVE_N, WAVE_SPACING = (32, 4, 4), 1.0
# softening length (Newtonian beyond it) of two grid spacings: with a softening far below
# the spacing the gas of the offset grid couples to its nearest dark-matter particles
# (a lattice-scale force the continuum does not have): with 0.1 the gas contrast comes
# out 24 % below linear theory and the dark matter's 4 % above, with 1.0 20 % below
SOFT = 2.0
WAVE_A_BEGIN, WAVE_A_END, WAVE_DELTA0 = 0.01, 0.1, 0.003


def two_fluid_linear_theory(a, a_i=WAVE_A_BEGIN, delta0=WAVE_DELTA0, fb=BARYON_FRACTION):
    """Einstein-de Sitter, pressureless: dark matter starts with delta_c = delta0 in the
    growing mode (v = -a H delta0 sin(kq)/k), the gas unperturbed and at rest. The total
    delta_m = fb delta_b + (1-fb) delta_c is then a pure growing mode, delta_m =
    (1-fb) delta0 a/a_i; the difference delta_c - delta_b obeys D'' + 2 H D' = 0, so
    delta_c - delta_b = delta0 (3 - 2 (a_i/a)^1/2). Returns (delta_b, delta_c)."""
    difference = delta0 * (3.0 - 2.0 * math.sqrt(a_i / a))
    delta_b = (1.0 - fb) * delta0 * (a / a_i) - (1.0 - fb) * difference
    return delta_b, delta_b + difference


def test_two_fluid_linear_theory_starts_from_the_initial_state():
    delta_b, delta_c = two_fluid_linear_theory(WAVE_A_BEGIN)
    assert delta_b == pytest.approx(0.0, abs=1e-15) and delta_c == pytest.approx(WAVE_DELTA0, rel=1e-14)
    # and the gas lags behind: at a = 0.1 it has 73 % of the dark-matter contrast
    delta_b, delta_c = two_fluid_linear_theory(WAVE_A_END)
    assert 0.7 < delta_b / delta_c < 0.76


def wave_script():
    """A plane wave along x in the dark matter only (Zel'dovich growing mode, contrast
    delta0 at a_i), uniform cold gas at rest, Einstein-de Sitter, to a = 0.1."""
    L = WAVE_N[0] * WAVE_SPACING
    k = 2 * math.pi / L
    a_i = WAVE_A_BEGIN
    vamp = a_i * H0 * a_i ** -1.5 * WAVE_DELTA0 / k
    return mixed_box(WAVE_N, WAVE_SPACING) + f"""
write_dump all custom q.dump id type x modify format float %.17g
variable vx atom {-vamp!r}*sin({k!r}*x)
variable dx atom {-WAVE_DELTA0 / k!r}*sin({k!r}*x)
velocity dm set v_vx 0 0 units box
displace_atoms dm move v_dx 0 0 units box
""" + FORCES.format(mesh="64 8 8", soft=SOFT) + f"""
fix cosmo all disph/cosmo H0 {H0} begin a {a_i} end a {WAVE_A_END} dlna 0.02
run 10000
write_dump all custom end.dump id type x vx modify format float %.17g
"""


def displacement_amplitude(q, x, L):
    """A of the displacement x - q = A sin(kq) (least squares); the linear density
    contrast is -A k."""
    k = 2 * math.pi / L
    d = np.mod(x - q + 0.5 * L, L) - 0.5 * L
    shape = np.sin(k * q)
    return np.dot(d, shape) / np.dot(shape, shape), np.max(np.abs(d - np.dot(d, shape) / np.dot(shape, shape) * shape))


@pytest.mark.parametrize("nprocs", [1, 2])
def test_gas_falls_into_the_dark_matter_wave_as_linear_theory(tmp_path, nprocs):
    """Only the dark matter is perturbed: the gas must fall into its potential wells
    (displacements in phase with the dark matter's) and reach the contrast of two-fluid
    linear theory. Measured at a = 0.1: delta_b 0.01908 (theory 0.01923, -0.8 %), delta_c
    0.02620 (0.02634, -0.5 %); 1 and 2 ranks alike. Without the dark matter's gravity on
    the gas delta_b would stay 0."""
    cwd = str(tmp_path)
    log = lmp_mpi(nprocs, wave_script(), cwd)
    assert "reached a = 0.1 (z = 9)" in log
    L = WAVE_N[0] * WAVE_SPACING
    q, end = read_last_dump(tmp_path / "q.dump"), read_last_dump(tmp_path / "end.dump")
    k = 2 * math.pi / L
    expected = dict(zip((1, 2), two_fluid_linear_theory(WAVE_A_END)))
    for ptype in (1, 2):
        sel = q["type"] == ptype
        amp, residual = displacement_amplitude(q["x"][sel], end["x"][sel], L)
        delta = -amp * k
        assert delta > 0    # in phase with the dark matter's overdensity at kq = 0
        assert delta == pytest.approx(expected[ptype], rel=0.015), (ptype, delta, expected[ptype])
        # one plane wave: no other displacement pattern
        assert residual < 0.02 * abs(amp)


def run_small(text):
    import sphdi
    lmp = sphdi.lammps()
    try:
        lmp.commands_string(text)
    finally:
        lmp.close()


SMALL_BOX = mixed_box((4, 4, 4), 2.5)
GOOD = dict(pair=FORCES.format(mesh="8 8 8", soft=0.5).replace("fix h gas disph/h 50\n", ""),
            h="fix h gas disph/h 20", cosmo=f"fix cosmo all disph/cosmo H0 {H0} begin z 99 end z 98")


def small_script(pair=GOOD["pair"], h=GOOD["h"], cosmo=GOOD["cosmo"], setup=""):
    return SMALL_BOX + setup + "\n" + pair + "\n" + h + "\n" + cosmo + "\nrun 3 post no\n"


def test_good_small_mixed_input_runs():
    run_small(small_script())


@pytest.mark.parametrize("changes,message", [
    # dark matter in the SPH group: its type has no pair disph coefficient
    (dict(h="fix h all disph/h 20"),
     r"64 atoms of type 2 are in group all of fix h, but type 2 has no pair disph coefficient"),
    # a gas type partly outside the group
    (dict(setup="group few id 1:10", h="fix h few disph/h 5"),
     r"type 1 has a pair disph coefficient \(gamma 1\.66.*\), but 54 of its atoms are not in group few "
     r"of fix h"),
    # pair disph on every type (dark matter with a gas coefficient), the SPH on the gas only
    (dict(pair=GOOD["pair"].replace("pair_coeff 1 1 disph", "pair_coeff * * disph")),
     r"type 2 has a pair disph coefficient .* but 64 of its atoms are not in group gas of fix h"),
    # a gas particle without internal energy
    (dict(setup="set atom 3 sph/e 0.0"),
     r"atom 3 has internal energy esph = 0 \(must be finite and > 0\) at step 0 \(type 1, gas of group gas\)"),
    # the gas not in a fix integrating esph (the dark matter needs none)
    (dict(cosmo="fix nve all nve"), r"64 of 64 atoms are in no fix that integrates the internal energy"
                                    r".*the atoms counted are the gas, group gas of fix disph/h"),
    # two gas types of different gamma in a comoving run
    (dict(setup="set atom 1 type 2", pair=GOOD["pair"].replace("pair_coeff 1 1 disph 1.6666666666666667",
                                                               "pair_coeff 1 1 disph 1.6666666666666667\n"
                                                               "pair_coeff 2 2 disph 1.4"),
          h="fix h all disph/h 20"),
     r"Fix disph/cosmo needs one gamma for all gas types, got 1\.66.* \(type 1\) and 1\.4 \(type 2\)"),
])
def test_bad_mixed_input_names_the_type_and_group(changes, message):
    with pytest.raises(Exception, match=message):
        run_small(small_script(**changes))


def test_dark_matter_box_grows_as_linear_theory(tmp_path):
    """A dark-matter-only box, 32^3 particles, 300 Mpc, Planck-like flat Lambda-CDM, 2LPT
    at z = 49, fix disph/cosmo with pair_style grav/long + PPPM alone (no pair disph, no
    fix disph/h): the power of the two largest k bins (1.3 and 2.2 k_f) grows as
    D(a)^2 to within 3 % down to z = 3 (measured: 0.992 and 0.989 at z = 9, 0.980 and
    0.977 at z = 3; 0.959 and 0.956 at z = 1, doc/cosmology.md). A gravity 5 % too weak
    would leave them about 15 % low at z = 3."""
    from sphdi import linear_growth

    result = linear_growth.run_linear_growth(str(tmp_path), n=32, outputs=(9.0, 3.0), dlna=0.05)
    kf = 2 * math.pi / linear_growth.DEFAULT_BOX
    k = np.array(result["k"])
    assert k[0] == pytest.approx(1.28 * kf, rel=0.01) and k[1] == pytest.approx(2.23 * kf, rel=0.01)
    for z, ratios in zip(result["z"], result["ratios"]):
        np.testing.assert_allclose(ratios[:2], 1.0, atol=0.03, err_msg=f"z = {z}")


def test_dmgas_example_prints_its_expected_numbers(tmp_path):
    """examples/cosmology/dmgas/in.dmgas as checked in: the last line of its README."""
    from pathlib import Path
    here = Path(__file__).parents[2] / "examples" / "cosmology" / "dmgas"
    log = lmp_mpi(1, (here / "in.dmgas").read_text(), str(tmp_path))
    line = [l for l in log.splitlines() if l.startswith("a=0.1:")][0]
    readme = (here / "README.md").read_text()
    assert line in readme, line
    words = line.split()
    values = {"gas": (float(words[6]), float(words[8])), "dm": (float(words[10]), float(words[12]))}
    for measured, theory in values.values():
        assert measured == pytest.approx(theory, rel=0.015)


def test_lattice_growth_converges_to_the_continuum_as_the_spacing_squared(tmp_path):
    """The dynamical matrix M(k) of the dark-matter lattice under grav/long + PPPM (the
    force per unit displacement of a plane wave, over 4 pi G rho_mean m; k k / k^2 in a
    continuum), measured from LAMMPS' forces on an 8^3 and a 16^3 lattice in the same
    300 Mpc box. It depends on k times the spacing only (softening, cutoff and mesh
    scale with the spacing): M at 2 k_f on 16^3 is M at k_f on 8^3 (measured to 2e-5).
    Its departure from the continuum is (k spacing)^2: the longitudinal eigenvalue
    minus 1 at 2 k_f is 3.87, 3.93 and 3.78 times that at k_f along [100], [110], [111]
    (+0.0039, -0.0138, -0.0311 at k_f on 16^3; 4 minus the (k spacing)^4 term), the
    transverse ones 3.84, 3.96, 3.81 times: at a fixed physical k the lattice's error
    in the growth falls as n^-2."""
    from sphdi import linear_growth

    m8 = linear_growth.lattice_dynamical_matrix(str(tmp_path / "n8"), 8)
    m16 = linear_growth.lattice_dynamical_matrix(str(tmp_path / "n16"), 16)
    for direction in ((1, 0, 0), (1, 1, 0), (1, 1, 1)):
        kv = np.array(direction)
        assert np.max(np.abs(m16[(...,) + tuple(kv)].imag)) < 1e-4    # real: the lattice has inversion symmetry
        np.testing.assert_allclose(m16[(...,) + tuple(2 * kv)].real, m8[(...,) + tuple(kv)].real, atol=2e-4)
        khat = kv / np.linalg.norm(kv)
        near, far = (m16[(...,) + tuple(s * kv)].real for s in (1, 2))
        for matrix in (near, far):     # the longitudinal direction is an eigenvector on these axes
            np.testing.assert_allclose(matrix @ khat, (khat @ matrix @ khat) * khat, atol=1e-4)
        deviation = [khat @ m @ khat - 1.0 for m in (near, far)]
        assert 0.001 < abs(deviation[0]) < 0.05, direction
        assert deviation[1] / deviation[0] == pytest.approx(4.0, rel=0.1), direction
        transverse = [np.trace(m) - khat @ m @ khat for m in (near, far)]
        assert transverse[1] / transverse[0] == pytest.approx(4.0, rel=0.1), direction


def test_linear_growth_is_that_of_the_particle_lattice(tmp_path):
    """The deficit of the growth is the lattice's, not the integrator's: a 16^3
    dark-matter box with sigma8 = 0.01 (every mode linear to z = 0), z = 49 to 0, against
    the linear theory of the same lattice (each mode grown with the eigenvalues of its
    measured dynamical matrix, sphdi.linear_growth.lattice_growth_ratios). Measured:
    the first four bins are 2.0, 8.2, 15 and 24 % below D^2 at z = 0 and agree with the
    lattice theory to 0.25 % (at every output); a kick factor or gravity 1 % off would
    move them by about 2.5 % at z = 0 (the continuum growth would miss them by up to 24 %)."""
    from sphdi import linear_growth
    from sphdi.cosmology import Cosmology

    result = linear_growth.run_linear_growth(str(tmp_path), n=16, outputs=(9.0, 1.0, 0.0), dlna=0.05,
                                             cosmology=Cosmology(sigma8=0.01), lattice=True)
    measured = np.array(result["ratios"])[:, :4]
    theory = np.array(result["lattice"])[:, :4]
    np.testing.assert_allclose(measured, theory, rtol=5e-3)
    assert theory[-1, 0] < 0.99 and theory[-1, 3] < 0.8      # the lattice effect is far above the tolerance
    assert np.all(np.diff(theory[-1]) < 0)                    # and grows with k
