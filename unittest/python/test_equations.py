"""pair disph + fix disph/h against the brute-force reference (doc/theory.md,
sections 2-6), and the exact conservation laws of the semi-discrete equations."""
import os
import re

import numpy as np
import pytest

import reference_sph as ref
import sph_setup as S
from sphdi import lammps_data

GAMMA = 5 / 3


def random_gas(dim, seed=2, n3=6, n2=14, jitter=0.3, vscale=0.3):
    n = n3 if dim == 3 else n2
    x = S.perturbed_lattice(n, dim, jitter=jitter, seed=seed)
    N = len(x)
    rng = np.random.default_rng(seed)
    v = rng.normal(0, vscale, (N, 3))
    if dim == 2:
        v[:, 2] = 0
    mass = np.full(N, 1.0 / N)
    esph = mass * rng.uniform(1, 2, N)
    return x, v, mass, esph


def nngb_for(dim):
    return 40 if dim == 3 else 20


def relative_errors(st, r):
    fe = np.abs(st["f"] - r["force"]).max() / np.abs(r["force"]).max()
    de = np.abs(st["desph"] - r["desph"]).max() / np.abs(r["desph"]).max()
    return fe, de


VISCOSITY = {"off": ("viscosity 0 0", 0.0, False), "on": ("viscosity 1 3", 1.0, False),
             "balsara": ("viscosity 1 3 switch balsara", 1.0, True)}


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("formulation", ["disph", "ssph"])
@pytest.mark.parametrize("visc", ["off", "on", "balsara"])
def test_matches_reference_and_conserves(dim, formulation, visc):
    x, v, mass, esph = random_gas(dim)
    keyword, alpha, balsara = VISCOSITY[visc]
    lmp = S.build(x, v, mass, esph, dim, (1, 1, 1), pair=f"disph {formulation} {keyword}",
                  nngb=nngb_for(dim))
    st = S.run0(lmp)
    lmp.close()
    r = ref.evaluate(st["x"], st["v"], mass, esph, np.full(len(mass), GAMMA), st["h"], dim,
                     (1, 1, 1), (True,) * 3, formulation, alpha=alpha, balsara=balsara)
    fe, de = relative_errors(st, r)
    assert fe < 1e-12 and de < 1e-12, (fe, de)
    assert np.allclose(st["pressure"], r["P"], rtol=1e-12)
    # no interacting pair missed: same neighbor counts as the O(N^2) search
    assert np.array_equal(st["neighbors"].astype(int), r["neighbors"])
    # exact conservation of momentum and energy of the semi-discrete equations
    f, vv, de_dt = st["f"], st["v"], st["desph"]
    assert np.abs(f.sum(0)).max() <= 1e-10 * np.abs(f).sum()
    energy_rate = (vv * f).sum() + de_dt.sum()
    assert abs(energy_rate) <= 1e-10 * (np.abs(vv * f).sum() + np.abs(de_dt).sum())


@pytest.mark.parametrize("kernel,gradient", [("cubic", "exact"), ("wendland2", "exact"),
                                             ("wendland4", "exact")])
def test_other_kernels_match_reference(kernel, gradient):
    dim = 3
    x, v, mass, esph = random_gas(dim)
    lmp = S.build(x, v, mass, esph, dim, (1, 1, 1),
                  pair=f"disph disph kernel {kernel} gradient {gradient} viscosity 1 3",
                  nngb=60)
    st = S.run0(lmp)
    lmp.close()
    r = ref.evaluate(st["x"], st["v"], mass, esph, np.full(len(mass), GAMMA), st["h"], dim,
                     (1, 1, 1), (True,) * 3, "disph", kernel=kernel, tc92=False, alpha=1.0)
    fe, de = relative_errors(st, r)
    assert fe < 1e-12 and de < 1e-12, (fe, de)


@pytest.mark.parametrize("exponent", [0.1, 0.5])
def test_energy_exponent_matches_reference(exponent):
    """DISPH with x = ((gamma-1) m u)^k (Saitoh & Makino 2013 sec. 2.3), for strong
    shocks: the same equations with another volume weight, conserved exactly."""
    dim = 3
    x, v, mass, esph = random_gas(dim, seed=17)
    lmp = S.build(x, v, mass, esph, dim, (1, 1, 1),
                  pair=f"disph disph viscosity 1 3 exponent {exponent}", nngb=40)
    st = S.run0(lmp)
    lmp.close()
    r = ref.evaluate(st["x"], st["v"], mass, esph, np.full(len(mass), GAMMA), st["h"], dim,
                     (1, 1, 1), (True,) * 3, "disph", alpha=1.0, exponent=exponent)
    fe, de = relative_errors(st, r)
    assert fe < 1e-12 and de < 1e-12, (fe, de)
    assert np.allclose(st["pressure"], r["P"], rtol=1e-12)
    energy_rate = (st["v"] * st["f"]).sum() + st["desph"].sum()
    assert abs(energy_rate) <= 1e-10 * (np.abs(st["v"] * st["f"]).sum() + np.abs(st["desph"]).sum())


def test_exponent_auto_chooses_k_from_the_energy_contrast(tmp_path):
    """exponent auto C: k = ln C / ln R, R = max/min of (gamma-1) m u over the gas, so
    that the weights x = ((gamma-1) m u)^k span the factor C: here a gas with u
    from 1 to 1e6 and C = 100 runs as exponent 1/3 (the same forces and rates to
    round-off), chosen once; a gas spanning less than C keeps k = 1."""
    dim = 3
    x, v, mass, esph = random_gas(dim, seed=17)
    esph = esph.copy()
    esph[::7] *= 1e6 / esph[::7].max() * esph.min()    # the hot ones: R = 1e6 exactly
    ratio = esph.max() / esph.min()
    assert ratio == pytest.approx(1e6, rel=1e-12)
    k = float(np.log(100.0) / np.log(ratio))
    runs = {}
    for name, keyword in (("auto", "exponent auto 100"), ("given", f"exponent {k!r}")):
        lmp = S.build(x, v, mass, esph, dim, (1, 1, 1), pair=f"disph disph viscosity 1 3 {keyword}", nngb=40)
        lmp.command(f"log {tmp_path}/log.{name}")
        runs[name] = S.run0(lmp)
        if name == "auto":
            lmp.command("set atom 1 sph/e 1e9")     # a later run keeps the k of the first
            lmp.command("run 0 post no")
        lmp.close()
    a, b = runs["auto"], runs["given"]
    assert np.abs(a["f"] - b["f"]).max() <= 1e-12 * np.abs(b["f"]).max()
    assert np.abs(a["desph"] - b["desph"]).max() <= 1e-12 * np.abs(b["desph"]).max()
    chosen = re.findall(r"exponent auto 100: \(gamma-1\) m u of the gas spans a factor (\S+), energy "
                        r"exponent k = (\S+)", (tmp_path / "log.auto").read_text())
    assert len(chosen) == 1 and float(chosen[0][0]) == pytest.approx(1e6, rel=1e-3)
    assert float(chosen[0][1]) == pytest.approx(k, rel=1e-5)
    # a contrast below C: plain DISPH
    x, v, mass, esph = random_gas(dim, seed=17)
    out = {}
    for keyword in ("exponent auto 100", ""):
        lmp = S.build(x, v, mass, esph, dim, (1, 1, 1), pair=f"disph disph viscosity 1 3 {keyword}", nngb=40)
        out[keyword] = S.run0(lmp)
        lmp.close()
    assert np.array_equal(out["exponent auto 100"]["f"], out[""]["f"])


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("formulation", ["disph", "ssph"])
def test_angular_momentum_open_box(dim, formulation):
    x, v, mass, esph = random_gas(dim, seed=5)
    lmp = S.build(x, v, mass, esph, dim, (1, 1, 1), periodic=(False, False, dim == 2),
                  pair=f"disph {formulation} viscosity 1 3", nngb=nngb_for(dim),
                  fix_h_extra="hgrow 3")
    st = S.run0(lmp)
    lmp.close()
    torque = np.cross(st["x"], st["f"]).sum(0)
    scale = np.abs(np.cross(st["x"], st["f"])).sum()
    assert np.abs(torque).max() <= 1e-10 * scale
    assert np.abs(st["f"].sum(0)).max() <= 1e-10 * np.abs(st["f"]).sum()


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("formulation", ["disph", "ssph"])
def test_uniform_lattice_is_in_equilibrium(dim, formulation):
    x = S.perturbed_lattice(6 if dim == 3 else 12, dim)
    N = len(x)
    mass = np.full(N, 1.0 / N)
    esph = mass * 1.5
    lmp = S.build(x, np.zeros((N, 3)), mass, esph, dim, (1, 1, 1),
                  pair=f"disph {formulation}", nngb=nngb_for(dim))
    st = S.run0(lmp)
    lmp.close()
    # scale of a single neighbor's push: m P / (rho h)
    scale = mass[0] * st["pressure"].mean() / (st["rho"].mean() * st["h"].mean())
    assert np.abs(st["f"]).max() <= 1e-12 * scale
    assert np.abs(st["desph"]).max() == 0.0
    assert np.allclose(st["pressure"], st["pressure"][0], rtol=1e-12)


@pytest.mark.parametrize("formulation", ["disph", "ssph"])
def test_galilean_invariance(formulation):
    dim = 3
    x, v, mass, esph = random_gas(dim, seed=7)
    boost = np.array([3.0, -1.5, 0.7])
    results = []
    for vel in (v, v + boost):
        lmp = S.build(x, vel, mass, esph, dim, (1, 1, 1),
                      pair=f"disph {formulation} viscosity 1 3 switch balsara", nngb=40)
        results.append(S.run0(lmp))
        lmp.close()
    a, b = results
    assert np.abs(a["f"] - b["f"]).max() <= 1e-12 * np.abs(a["f"]).max()
    assert np.abs(a["desph"] - b["desph"]).max() <= 1e-12 * np.abs(a["desph"]).max()


@pytest.mark.parametrize("dim", [2, 3])
def test_disph_equals_ssph_for_equal_mass_uniform_u(dim):
    x, v, mass, _ = random_gas(dim, seed=11)
    esph = mass * 1.3
    out = {}
    for form in ("disph", "ssph"):
        lmp = S.build(x, v, mass, esph, dim, (1, 1, 1), pair=f"disph {form} viscosity 1 3",
                      nngb=nngb_for(dim))
        out[form] = S.run0(lmp)
        lmp.close()
    a, b = out["disph"], out["ssph"]
    assert np.abs(a["h"] - b["h"]).max() <= 1e-12 * a["h"].max()
    assert np.abs(a["f"] - b["f"]).max() <= 1e-10 * np.abs(a["f"]).max()
    assert np.abs(a["desph"] - b["desph"]).max() <= 1e-10 * np.abs(a["desph"]).max()


def test_cfl_time_step_and_elapsed_time(tmp_path):
    """fix disph/dt sets dt = CFL min_i 2h_i / v_sig,i with v_sig,i = max(2c_i,
    max_{r_ij < 2h_i} c_i + c_j - beta min(w_ij, 0)); the elapsed time stays the sum
    of the steps taken."""
    dim = 3
    x, v, mass, esph = random_gas(dim, seed=13, vscale=1.0)
    lmp = S.build(x, v, mass, esph, dim, (1, 1, 1), pair="disph disph viscosity 1 3", nngb=40)
    lmp.commands_string("fix cfl all disph/dt 0.25\nvariable t equal time")
    st = S.run0(lmp)
    dt_fix = lmp.numpy.extract_fix("cfl", 0, 0)
    gamma = np.full(len(mass), GAMMA)
    c = np.sqrt(gamma * (gamma - 1) * esph / mass)
    d = ref.separations(st["x"], (1, 1, 1), (True,) * 3)
    r = np.sqrt((d**2).sum(-1))
    w = ((st["v"][:, None, :] - st["v"][None, :, :]) * d).sum(-1) / np.where(r > 0, r, 1)
    pair_vsig = c[:, None] + c[None, :] - 3.0 * np.minimum(w, 0)
    inside = (r < 2 * st["h"][:, None]) & (r > 0)
    vsig = np.maximum(2 * c, np.where(inside, pair_vsig, 0).max(1))
    assert dt_fix == pytest.approx(0.25 * np.min(2 * st["h"] / vsig), rel=1e-12)
    # a run with changing dt: after each step, time advanced by the dt set at the
    # end of the previous step
    lmp.command("variable dtv equal dt")
    lmp.command(f"fix log all print 1 \"${{t}} ${{dtv}}\" file {tmp_path}/dt.txt screen no")
    lmp.command("run 10 post no")
    lmp.close()
    t, dt = np.loadtxt(f"{tmp_path}/dt.txt", unpack=True)
    assert np.ptp(dt) > 0    # the step really changed
    assert np.allclose(np.diff(t), dt[:-1], rtol=1e-12, atol=0)


@pytest.mark.parametrize("every", ["every/time 0.0013", "every/time v_next"])
def test_cfl_steps_end_on_the_dump_times(tmp_path, every):
    """With a time-based dump, fix disph/dt shortens the step so that one ends on
    each output time (multiples of Delta, or a variable's next time).  With
    dumptimes no the dumps fall on the first step after the output time."""
    dim = 3
    x, v, mass, esph = random_gas(dim, seed=13, vscale=1.0)
    times = {}
    for land in ("yes", "no"):
        lmp = S.build(x, v, mass, esph, dim, (1, 1, 1), pair="disph disph viscosity 1 3", nngb=40)
        lmp.commands_string(f"""
            fix cfl all disph/dt 0.25 dumptimes {land}
            variable next equal (floor(time/0.0013+1e-6)+1)*0.0013
            dump d all custom 1 {tmp_path}/{land}.* id x
            dump_modify d {every} time yes
            run 40 post no""")
        lmp.close()
        times[land] = sorted(snap["time"] for name in os.listdir(tmp_path) if name.startswith(land + ".")
                             for snap in lammps_data.read_dump(os.path.join(tmp_path, name)))
        for name in os.listdir(tmp_path):
            os.remove(os.path.join(tmp_path, name))
    t = np.array(times["yes"])
    k = np.round(t / 0.0013)
    assert len(k) >= 4 and np.all(np.diff(k) == 1)    # every output time, once
    assert np.abs(t - 0.0013 * k).max() <= 1e-15
    off = np.array(times["no"][1:]) - 0.0013 * np.arange(1, len(times["no"]))
    assert off.max() > 1e-6


@pytest.mark.parametrize("dim,nside,nngb,hmax", [(2, 12, 20, 0.12), (3, 7, 40, 0.17)])
@pytest.mark.parametrize("formulation", ["disph", "ssph"])
def test_clamped_h_forces_are_the_fixed_h_gradient(dim, nside, nngb, hmax, formulation):
    """fix disph/h overflow clamp: the free-surface particles of a gas cube in open
    space cannot reach NNGB below hmax and keep h = hmax.  Their h then does not
    depend on the positions, so their grad-h factor is 0 and the force is the
    Lagrangian one with those h fixed: m_k a_k = sum_j P_j dV_j/dr_k (x_j fixed,
    dV = m/rho), checked by central differences of the volume elements LAMMPS
    computes after displacing atom k.  The grad-h factor of a solved h would be
    wrong there by ~10-40 % of the largest force (the reference below); momentum,
    energy and angular momentum stay conserved to round-off."""
    x = S.perturbed_lattice(nside, dim, jitter=0.2, seed=3)
    N = len(x)
    rng = np.random.default_rng(3)
    v = rng.normal(0, 0.3, (N, 3))
    v[:, dim:] = 0
    mass = np.full(N, 1.0 / N)
    esph = mass * rng.uniform(1, 2, N)
    periodic = (False, False, dim == 2)
    lmp = S.build(x, v, mass, esph, dim, (1, 1, 1), periodic=periodic, nngb=nngb,
                  pair=f"disph {formulation} viscosity 0 0 gradient exact",
                  fix_h_extra=f"tol 1e-12 hmax {hmax} overflow clamp")
    st = S.run0(lmp)
    clamped = st["h"] == hmax
    assert 0 < clamped.sum() < N // 2
    assert lmp.extract_fix("h", 0, 1, 9) == clamped.sum()     # vector element 10
    assert np.all(st["grad_h_factor"][clamped] == 0.0)
    r = ref.evaluate(st["x"], st["v"], mass, esph, np.full(N, GAMMA), st["h"], dim, (1, 1, 1), periodic,
                     formulation, tc92=False)
    assert np.all(r["measure"][clamped] < nngb)
    assert np.abs(r["measure"][~clamped] / nngb - 1).max() <= 1e-12

    f, scale = st["f"], np.abs(st["f"]).max()
    assert np.abs(f.sum(0)).max() <= 1e-10 * np.abs(f).sum()
    torque = np.cross(st["x"], f)
    assert np.abs(torque.sum(0)).max() <= 1e-10 * np.abs(torque).sum()
    energy_rate = (st["v"] * f).sum() + st["desph"].sum()
    assert abs(energy_rate) <= 1e-10 * (np.abs(st["v"] * f).sum() + np.abs(st["desph"]).sum())

    separation = np.linalg.norm(st["x"][:, None, :] - st["x"][None, :, :], axis=-1)
    near = ~clamped & (separation[:, clamped] < 2 * hmax).any(1)
    inner = ~clamped & ~near
    picks = [np.flatnonzero(clamped)[0], np.flatnonzero(near)[0], np.flatnonzero(inner)[0]]
    # the solved-h grad-h factor at the clamped particles changes these forces
    # (and only these): the check below can tell the two apart
    assert np.abs(r["force"][picks[:2]] - f[picks[:2]]).max() > 0.05 * scale
    assert np.abs(r["force"][inner] - f[inner]).max() <= 1e-12 * scale

    _assert_force_is_volume_gradient(lmp, st, mass, picks, dim, scale)
    lmp.close()


def _assert_force_is_volume_gradient(lmp, st, mass, picks, dim, scale, eps=1e-5):
    """The Lagrangian force of the particles ``picks`` with the h of held particles
    fixed: m_k a_k = sum_j P_j dV_j/dr_k (x_j fixed, dV = m/rho), by central
    differences of the volume elements LAMMPS computes after displacing atom k."""
    lmp.command("dump probe all custom 1 /dev/null c_state[1]")
    for k in picks:
        for d in range(dim):
            volume = {}
            for sign in (1, -1):
                i = int(np.flatnonzero(lmp.numpy.extract_atom("id") == k + 1)[0])
                lmp.numpy.extract_atom("x")[i, d] = st["x"][k, d] + sign * eps
                lmp.command("run 0 post no")
                volume[sign] = mass / S.state(lmp)["rho"]
            i = int(np.flatnonzero(lmp.numpy.extract_atom("id") == k + 1)[0])
            lmp.numpy.extract_atom("x")[i, d] = st["x"][k, d]
            gradient = np.sum(st["pressure"] * (volume[1] - volume[-1])) / (2 * eps)
            assert abs(gradient - st["f"][k, d]) <= 1e-7 * scale, (k, d, gradient, st["f"][k, d])
    lmp.command("undump probe")


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("formulation", ["disph", "ssph"])
def test_h_held_at_hmin_has_the_fixed_h_gradient(dim, formulation):
    """fix disph/h hmin: a particle whose neighbor measure exceeds NNGB at h = hmin
    keeps h = hmin, which does not depend on the positions: like a clamped h, its
    grad-h factor is 0 and its force the fixed-h Lagrangian one; conservation
    holds to round-off."""
    x, v, mass, esph = random_gas(dim, seed=5)
    nngb = nngb_for(dim)
    solved = S.run0(S.build(x, v, mass, esph, dim, (1, 1, 1), nngb=nngb,
                            pair=f"disph {formulation} viscosity 0 0 gradient exact",
                            fix_h_extra="tol 1e-12"))
    hmin = float(np.quantile(solved["h"], 0.7))    # ~70 % of the particles below it
    lmp = S.build(x, v, mass, esph, dim, (1, 1, 1), nngb=nngb,
                  pair=f"disph {formulation} viscosity 0 0 gradient exact",
                  fix_h_extra=f"tol 1e-12 hmin {hmin!r}")
    st = S.run0(lmp)
    floored = st["h"] == hmin
    assert 0.5 <= floored.mean() < 1.0
    assert np.all(st["grad_h_factor"][floored] == 0.0)
    assert np.all(st["grad_h_factor"][~floored] != 0.0)
    f, scale = st["f"], np.abs(st["f"]).max()
    assert np.abs(f.sum(0)).max() <= 1e-10 * np.abs(f).sum()
    energy_rate = (st["v"] * f).sum() + st["desph"].sum()
    assert abs(energy_rate) <= 1e-10 * (np.abs(st["v"] * f).sum() + np.abs(st["desph"]).sum())
    picks = [np.flatnonzero(floored)[0], np.flatnonzero(~floored)[0]]
    _assert_force_is_volume_gradient(lmp, st, mass, picks, dim, scale)
    lmp.close()
