"""The time-dependent viscosity switches and the artificial conduction of pair disph
in a comoving run (fix disph/cosmo).

- A uniform gas at rest in an expanding Einstein-de Sitter box with switch mm97 or
  cd10: the comoving energy is unchanged to round-off (the physical u falls as
  a^(-3(gamma-1))), the Hubble flow is no compression (no source), and alpha_i
  decays from alpha_max to alpha_min on the physical decay time of the switch
  (physical h = a h_c, physical c = a^(-3(gamma-1)/2) c_c, cosmic time): the
  product of the exact per-step factors, to round-off, on 1 and 2 ranks alike.
- The conduction term of a comoving setup equals the brute-force reference of the
  physical gas (x = a x_c, u = a^(-3(gamma-1)) u_c) times a^(1 + 3(gamma-1)) (the
  energy rate is kicked with int dt/a and acts on u_c), and it moves energy only:
  its rates sum to zero to round-off, at the start and after a run with conduction.
"""
import numpy as np
import pytest

import reference_sph as ref
import sph_setup as S
from mpi_run import lmp_mpi
from test_equations import random_gas

GAMMA = 5.0 / 3.0
EPS = 3.0 * (GAMMA - 1.0)
H0 = 100.0
L, N = 10.0, 4
# comoving u_c of the uniform gas: its physical decay time is a few % of the Hubble time
U_COMOVING = 9.0e6
DECAY = {"mm97": ("switch mm97", 0.1, 1.0, 0.1), "cd10": ("switch cd10", 0.0, 2.0, 0.05)}


def uniform_script(switch):
    words = DECAY[switch][0]
    return f"""
units lj
atom_style sph
atom_modify map array
boundary p p p
lattice bcc {2.0 / (L / N) ** 3!r} origin 0.25 0.25 0.25
region box block 0 {N} 0 {N} 0 {N}
create_box 1 box
create_atoms 1 box
mass 1 1.0
set type 1 sph/e {U_COMOVING!r}
pair_style disph viscosity 1.0 2.0 {words}
pair_coeff * * {GAMMA!r}
fix h all disph/h 50
fix cosmo all disph/cosmo H0 {H0} begin z 99 end z 0 dlna 0.02
compute st all disph/atom
compute e all property/atom esph
compute esum all reduce sum c_e
compute amax all reduce max c_st[14]
compute amin all reduce min c_st[14]
compute hmean all reduce ave c_st[1]
compute cmean all reduce ave c_st[7]
thermo_modify norm no
fix series all print 1 &
  "$(time:%.17g) $(f_cosmo[1]:%.17g) $(c_esum:%.17g) $(c_amax:%.17g) $(c_amin:%.17g) $(c_hmean:%.17g) $(c_cmean:%.17g)" &
  file series.txt screen no
run 2000
"""


def uniform_series(tmp_path_factory, switch, nprocs):
    cwd = tmp_path_factory.mktemp(f"uniform_{switch}_{nprocs}")
    lmp_mpi(nprocs, uniform_script(switch), str(cwd))
    series = np.loadtxt(cwd / "series.txt")
    return series[np.unique(series[:, 0], return_index=True)[1]]


@pytest.mark.parametrize("switch", list(DECAY))
def test_switch_in_uniform_expanding_gas(tmp_path_factory, switch):
    _, alpha_min, alpha_max, decay = DECAY[switch]
    one = uniform_series(tmp_path_factory, switch, 1)
    two = uniform_series(tmp_path_factory, switch, 2)
    np.testing.assert_allclose(two, one, rtol=1e-13, atol=1e-300)
    t, a, esum, amax, amin, h, c = one.T
    assert a[0] == pytest.approx(0.01, rel=1e-14) and a[-1] == pytest.approx(1.0, rel=1e-12)
    # comoving energy kept to round-off: physical u = u_c a^(-3(gamma-1)), no viscous heating
    np.testing.assert_allclose(esum, esum[0], rtol=1e-13)
    # every particle has the same alpha (a uniform gas)
    np.testing.assert_allclose(amin, amax, rtol=1e-13, atol=1e-15)
    # the decay rate of the step from t_k to t_k+1 at its end state: mm97 1/tau = C c / h,
    # cd10 1/tau = l v_sig / (2 h) = l c / h (receding pairs: v_sig = 2 c), physical c and h
    rate = decay * c[1:] * a[1:] ** (-0.5 * EPS) / (h[1:] * a[1:])
    exponent = np.concatenate([[0.0], np.cumsum(rate * np.diff(t))])
    expected = alpha_min + (alpha_max - alpha_min) * np.exp(-exponent)
    assert amax[0] == alpha_max and exponent[-1] > 10.0    # alpha_max to alpha_min
    np.testing.assert_allclose(amax - alpha_min, expected - alpha_min, rtol=1e-10, atol=1e-15)
    assert amax[-1] - alpha_min < 1e-4 * (alpha_max - alpha_min)
    # with the comoving h and c (a factor a^(1 + EPS/2) = a^2 slower) alpha would
    # hardly decay in this run: the test sees the difference
    comoving = decay * c[1:] / h[1:]
    assert np.sum(comoving * np.diff(t)) < 0.1 * exponent[-1]


A_COND = 0.5    # scale factor of the conduction setups


def comoving_setup(formulation, extra, x, v, mass, esph, steps=0):
    """pair disph with fix disph/cosmo at a = A_COND (no gravity; H0 = 1): the state
    of a run 0 (after ``steps`` steps)."""
    lmp = S.build(x, v, mass, esph, 3, (1, 1, 1), nngb=40, pair=f"disph {formulation} viscosity 1 3 {extra}")
    lmp.commands_string(f"""
        unfix integrate
        fix cosmo all disph/cosmo H0 1.0 begin a {A_COND} end a 1.0 dlna 0.001
        """)
    if steps:
        lmp.command(f"run {steps} post no")
    st = S.run0(lmp)
    lmp.close()
    return st


@pytest.mark.parametrize("formulation", ["disph", "ssph"])
def test_comoving_conduction_is_the_physical_one(formulation):
    x, v, mass, esph = random_gas(3, seed=31)
    on = comoving_setup(formulation, "conduction 0.8 price", x, v, mass, esph)
    off = comoving_setup(formulation, "", x, v, mass, esph)
    a = A_COND
    physical = ref.evaluate(a * on["x"], on["v"], mass, esph * a ** -EPS, np.full(len(mass), GAMMA), a * on["h"],
                            3, (a, a, a), (True,) * 3, formulation, alpha=1.0, conduction=0.8,
                            conduction_signal="price")
    cond = on["desph"] - off["desph"]
    expected = a ** (1.0 + EPS) * physical["conduction_desph"]
    assert np.abs(expected).max() > 1e-3 * np.abs(off["desph"]).max()
    assert np.abs(cond - expected).max() <= 1e-12 * np.abs(on["desph"]).max()
    assert abs(cond.sum()) <= 1e-13 * np.abs(cond).sum()
    assert np.array_equal(on["f"], off["f"])    # conduction moves no momentum


@pytest.mark.parametrize("signal", ["price", "velocity"])
def test_comoving_conduction_moves_energy_only_during_a_run(signal):
    """After 20 comoving steps with conduction (the gas has moved and mixed its u),
    the conduction rates of the state still sum to zero to round-off."""
    x, v, mass, esph = random_gas(3, seed=37)
    lmp = S.build(x, v, mass, esph, 3, (1, 1, 1), nngb=40, pair=f"disph disph viscosity 1 3 conduction 0.8 {signal}")
    lmp.commands_string(f"""
        unfix integrate
        fix cosmo all disph/cosmo H0 1.0 begin a {A_COND} end a 1.0 dlna 0.001
        run 20 post no
        """)
    on = S.run0(lmp)
    lmp.commands_string("""
        pair_style disph disph viscosity 1 3
        pair_coeff * * 1.6666666666666667
        """)
    off = S.run0(lmp)
    lmp.close()
    assert np.abs(on["x"] - x).max() > 1e-4    # the gas moved
    cond = on["desph"] - off["desph"]
    assert np.abs(cond).max() > 1e-3 * np.abs(off["desph"]).max()
    assert abs(cond.sum()) <= 1e-12 * np.abs(on["desph"]).sum()
    assert np.array_equal(on["f"], off["f"])
