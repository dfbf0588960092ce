"""Artificial conduction of internal energy (pair_style disph ... conduction ALPHA_U
price|velocity): against the brute-force reference, exactly conservative pair by
pair, without effect on the forces, silent at a contact in pressure equilibrium,
and a diffusion from hot to cold."""
import numpy as np
import pytest

import reference_sph as ref
import sph_setup as S
from test_equations import GAMMA, nngb_for, random_gas


def conduction_run0(dim, formulation, extra, x, v, mass, esph, types=None):
    lmp = S.build(x, v, mass, esph, dim, (1, 1, 1), types=types, nngb=nngb_for(dim),
                  pair=f"disph {formulation} viscosity 1 3 {extra}")
    st = S.run0(lmp)
    lmp.close()
    return st


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("formulation", ["disph", "ssph"])
@pytest.mark.parametrize("signal", ["price", "velocity"])
def test_matches_reference_conserves_and_leaves_forces(dim, formulation, signal):
    x, v, mass, esph = random_gas(dim, seed=23)
    off = conduction_run0(dim, formulation, "", x, v, mass, esph)
    on = conduction_run0(dim, formulation, f"conduction 0.8 {signal}", x, v, mass, esph)
    r = ref.evaluate(on["x"], on["v"], mass, esph, np.full(len(mass), GAMMA), on["h"], dim,
                     (1, 1, 1), (True,) * 3, formulation, alpha=1.0, conduction=0.8,
                     conduction_signal=signal)
    # the conduction term per particle, against the O(N^2) sums
    cond = on["desph"] - off["desph"]
    scale = np.abs(r["conduction_desph"]).max()
    assert scale > 1e-3 * np.abs(off["desph"]).max()    # the term is not negligible here
    assert np.abs(cond - r["conduction_desph"]).max() <= 1e-12 * np.abs(on["desph"]).max()
    assert np.abs(on["desph"] - r["desph"]).max() <= 1e-12 * np.abs(r["desph"]).max()
    # pair by pair conservative: the thermal energy it moves sums to zero
    assert abs(cond.sum()) <= 1e-13 * np.abs(cond).sum()
    energy_rate = (on["v"] * on["f"]).sum() + on["desph"].sum()
    assert abs(energy_rate) <= 1e-10 * (np.abs(on["v"] * on["f"]).sum() + np.abs(on["desph"]).sum())
    # conduction does not touch the forces: momentum and the trajectory's forces unchanged
    assert np.array_equal(on["f"], off["f"])


def stationary_step(dim, formulation, signal, u_hot=4.0, steps=40):
    """A periodic lattice at rest (fix sph/stationary: positions and velocities held,
    esph integrated), u = u_hot in the half x < 1/2 and 1 elsewhere, equal masses:
    a step of u and of pressure. Returns u at the start and after ``steps``, and the
    total thermal energy of every step."""
    x = S.perturbed_lattice(8 if dim == 3 else 16, dim, jitter=0.0)
    N = len(x)
    mass = np.full(N, 1.0 / N)
    u0 = np.where(x[:, 0] < 0.5, u_hot, 1.0)
    lmp = S.build(x, np.zeros((N, 3)), mass, mass * u0, dim, (1, 1, 1), nngb=nngb_for(dim),
                  pair=f"disph {formulation} conduction 1 {signal}")
    lmp.commands_string("""
        unfix integrate
        fix integrate all sph/stationary
        timestep 2e-3
        """)
    energy = [mass @ u0]
    for _ in range(steps):
        lmp.command("run 1 post no")
        energy.append(S.state(lmp)["esph"].sum())
    u = S.state(lmp)["esph"] / mass
    lmp.close()
    return x, u0, u, np.array(energy)


@pytest.mark.parametrize("formulation", ["disph", "ssph"])
def test_heat_flows_from_hot_to_cold_and_energy_is_exact(formulation):
    """Across a step of u (and of P: the particles are equally spaced and equally
    heavy) at rest, Price's conduction cools the hot side and warms the cold
    side at the interface; the pressure forces do no work (nothing moves), so
    the total thermal energy is that of the conduction alone: conserved to
    round-off over the steps while u changes by O(1)."""
    x, u0, u, energy = stationary_step(2, formulation, "price")
    hot = x[:, 0] < 0.5
    assert u[hot].mean() < u0[hot].mean() and u[~hot].mean() > u0[~hot].mean()
    assert np.abs(u - u0).max() > 0.05 * u0.max()
    # the hottest particles stay below the hot value, the coldest above the cold one
    assert u.max() <= 4.0 * (1 + 1e-14) and u.min() >= 1.0 * (1 - 1e-14)
    assert np.abs(energy / energy[0] - 1).max() <= 1e-13


def test_velocity_signal_is_off_at_rest():
    """The velocity signal speed |v_ij . r_ij| / r vanishes in a gas at rest: the
    same step of u does not conduct at all."""
    _, u0, u, _ = stationary_step(2, "disph", "velocity", steps=5)
    assert np.array_equal(u, u0)


def test_no_conduction_at_a_contact_in_pressure_equilibrium():
    """A contact at equal spacing: the inner particles are 4 times heavier and 4 times
    colder, so (gamma-1) m u, DISPH's volume weight, is the same everywhere and its
    smoothed pressure is uniform to round-off. Price's signal speed sqrt(|dP|/rho)
    is then ~sqrt(round-off): the contact is not diffused (the conduction rate is
    below 1e-6 of what SSPH's blip of the smoothed pressure drives on the same
    particles, where rho is smoothed over the contact and P jumps)."""
    dim = 2
    x = S.perturbed_lattice(16, dim, jitter=0.0)
    N = len(x)
    inner = np.abs(x[:, 0] - 0.5) < 0.25
    types = np.where(inner, 2, 1)
    mass = np.where(inner, 4.0, 1.0) / N
    esph = np.full(N, 1.5 / N)
    v = np.zeros((N, 3))
    rates = {}
    for formulation in ("disph", "ssph"):
        off = conduction_run0(dim, formulation, "", x, v, mass, esph, types)
        on = conduction_run0(dim, formulation, "conduction 1 price", x, v, mass, esph, types)
        rates[formulation] = np.abs(on["desph"] - off["desph"]).max()
        if formulation == "disph":
            assert np.ptp(on["pressure"]) <= 1e-13 * on["pressure"].mean()
    assert rates["ssph"] > 0.0
    assert rates["disph"] <= 1e-6 * rates["ssph"]


def thermo_energy_error(formulation, extra, steps=100):
    x, v, mass, esph = random_gas(3, seed=29, vscale=0.5)
    lmp = S.build(x, v, mass, esph, 3, (1, 1, 1), nngb=40,
                  pair=f"disph {formulation} viscosity 1 3 {extra}")
    lmp.commands_string("""
        fix dt all disph/dt 0.3
        thermo_style custom step etotal
        """)
    lmp.command("run 0 post no")
    e = [lmp.get_thermo("etotal")]
    for _ in range(steps // 10):
        lmp.command("run 10 post no")
        e.append(lmp.get_thermo("etotal"))
    e = np.array(e)
    u = S.state(lmp)["esph"] / mass
    lmp.close()
    return np.abs(e / e[0] - 1).max(), u


@pytest.mark.parametrize("formulation", ["disph", "ssph"])
def test_energy_error_of_a_run_is_that_of_the_integrator(formulation):
    """A random 3-D flow for 100 CFL steps: conduction moves thermal energy between
    particles but adds none, so kinetic + thermal energy keeps the time-integration
    error of the run without conduction (within a factor 2), while u differs."""
    err_off, u_off = thermo_energy_error(formulation, "")
    err_on, u_on = thermo_energy_error(formulation, "conduction 1 price")
    assert np.abs(u_on / u_off - 1).max() > 1e-2
    assert err_on <= 2.0 * err_off + 1e-12, (err_on, err_off)
