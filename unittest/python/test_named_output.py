"""Named per-particle output: the keywords of compute disph/atom select the same
numbers as the keyword-less 14 columns, which agree with the brute-force reference;
the Python snapshots carry h, n, P, rho and u by name for every scheme."""
import numpy as np
import pytest

import reference_sph as ref
import sph_setup as S
from sphdi import run, scenes

GAMMA = 5 / 3
# compute disph/atom's keywords, in the order of its keyword-less columns
KEYWORDS = ["h", "n", "P", "rho", "u", "dudt", "c", "divv", "curlv", "balsara", "gradh",
            "neighbors", "vsig", "alpha"]


def gas(dim, seed=4):
    x = S.perturbed_lattice(6 if dim == 3 else 14, dim, jitter=0.3, seed=seed)
    rng = np.random.default_rng(seed)
    v = rng.normal(0, 0.3, x.shape)
    if dim == 2:
        v[:, 2] = 0
    mass = np.full(len(x), 1.0 / len(x))
    return x, v, mass, mass * rng.uniform(1, 2, len(x))


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("formulation", ["disph", "ssph"])
def test_keywords_select_the_columns_and_match_the_reference(dim, formulation):
    x, v, mass, esph = gas(dim)
    lmp = S.build(x, v, mass, esph, dim, (1, 1, 1), gamma=GAMMA, nngb=40 if dim == 3 else 20,
                  pair=f"disph {formulation} viscosity 1 3 switch balsara")
    shuffled = list(np.random.default_rng(1).permutation(KEYWORDS))
    lmp.command("fix dt all disph/dt 0.3")    # so that vsig is computed
    lmp.command(f"compute named all disph/atom {' '.join(shuffled)}")
    lmp.command("compute rho all disph/atom rho")    # one keyword: a per-atom vector
    lmp.command("dump probe all custom 1 /dev/null c_state[1] c_named[1] c_rho")
    lmp.command("run 0 post no")
    st = S.state(lmp)
    nlocal = lmp.extract_global("nlocal")
    order = np.argsort(lmp.numpy.extract_atom("id")[:nlocal])
    named = np.array(lmp.numpy.extract_compute("named", 1, 2)[:nlocal])[order]
    rho_vector = np.array(lmp.numpy.extract_compute("rho", 1, 1)[:nlocal])[order]
    atom_rho = np.array(lmp.numpy.extract_atom("rho")[:nlocal])[order]
    lmp.close()
    for k, name in enumerate(shuffled):
        column = S.COLUMNS[KEYWORDS.index(name)]
        np.testing.assert_array_equal(named[:, k], st[column], err_msg=name)
    np.testing.assert_array_equal(rho_vector, st["rho"])
    # fix disph/h stores the mass density of its solve in the atoms' rho (run 0: the same esph)
    np.testing.assert_allclose(atom_rho, st["rho"], rtol=1e-14)
    assert np.all(st["divv"] != 0) and np.all(st["signal_velocity"] > 0)
    r = ref.evaluate(st["x"], st["v"], mass, esph, np.full(len(mass), GAMMA), st["h"], dim,
                     (1, 1, 1), (True,) * 3, formulation, alpha=1.0, balsara=True)
    by_name = dict(zip(shuffled, named.T))
    np.testing.assert_allclose(by_name["rho"], r["rho"], rtol=1e-12)
    np.testing.assert_allclose(by_name["P"], r["P"], rtol=1e-12)
    np.testing.assert_allclose(by_name["n"], r["number_density"], rtol=1e-12)
    np.testing.assert_allclose(by_name["gradh"], r["A"], rtol=1e-10, atol=1e-14 * np.abs(r["A"]).max())
    np.testing.assert_array_equal(by_name["neighbors"].astype(int), r["neighbors"])
    np.testing.assert_allclose(by_name["u"], esph / mass, rtol=1e-15)
    np.testing.assert_allclose(by_name["c"], np.sqrt(GAMMA * (GAMMA - 1) * esph / mass), rtol=1e-14)
    np.testing.assert_allclose(by_name["dudt"] * mass, r["desph"], rtol=1e-10,
                               atol=1e-12 * np.abs(r["desph"]).max())


@pytest.mark.parametrize("keywords,bad", [("h rhoo", "rhoo"), ("p", "p"), ("1", "1")])
def test_unknown_keyword_is_an_error_naming_it(keywords, bad):
    lmp = S.build(*gas(2), 2, (1, 1, 1))
    with pytest.raises(Exception, match=rf"Compute disph/atom: unknown keyword {bad} \(expected one or more of h n P rho"):
        lmp.command(f"compute bad all disph/atom {keywords}")
    lmp.close()


@pytest.mark.parametrize("scheme", ["disph", "ssph", "sph/idealgas"])
def test_snapshots_carry_the_named_quantities(scheme, tmp_path):
    """The t = 0 snapshot of run.run: h, n, P, rho, u by name, consistent with the
    raw columns (rho of the atoms, esph) and with the reference sums at those h."""
    scene = scenes.uniform(n=12, dimension=2, gamma=1.4, lattice_kind="hex", jitter=0.2, seed=2)
    result = run.run(scene, scheme, [], str(tmp_path))
    snap = result.snapshots[0]
    assert [c for c in snap["columns"] if c in run.NAMED] == list(run.NAMED)
    mass = scene.mass[0]
    rtol = 2e-16    # the binary dump holds the doubles: u = esph / m etc. to an ulp
    np.testing.assert_allclose(snap["u"], snap["c_e"] / mass, rtol=rtol)
    np.testing.assert_allclose(snap["rho"], snap["c_rho"], rtol=rtol)
    np.testing.assert_allclose(snap["P"], (scene.gamma - 1) * snap["rho"] * snap["u"], rtol=4 * rtol)
    if scheme == "sph/idealgas":
        np.testing.assert_allclose(snap["n"], snap["rho"] / mass, rtol=rtol)
        cut = run.idealgas_cutoffs(scene, 20)[1]
        np.testing.assert_allclose(snap["h"], 0.5 * cut, rtol=rtol)
        return
    lengths = [hi - lo for lo, hi in scene.box]
    x = np.c_[snap["x"], snap["y"], snap["z"]]
    r = ref.evaluate(x, np.zeros_like(x), np.full(scene.n, mass), snap["c_e"], np.full(scene.n, scene.gamma),
                     snap["h"], 2, lengths, (True,) * 3, scheme)
    np.testing.assert_allclose(snap["n"], r["number_density"], rtol=1e-12)
    np.testing.assert_allclose(snap["rho"], r["rho"], rtol=1e-12)
    np.testing.assert_allclose(snap["P"], r["P"], rtol=1e-12)
