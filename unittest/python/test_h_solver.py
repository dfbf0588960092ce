"""fix disph/h: the smoothing-length constraint on a strongly non-uniform particle
set, the neighbor search, and its limits."""
import re

import numpy as np
import pytest

import reference_sph as ref
import sph_setup as S

DENSITY_RATIO = 10.0


def graded_lattice(nx, nyz, dim, seed=3):
    """A lattice mapped by x -> x + a sin(2 pi x)/(2 pi): density varies smoothly by
    (1 + a)/(1 - a) = 10 along x; small jitter breaks the lattice symmetry."""
    a = (DENSITY_RATIO - 1) / (DENSITY_RATIO + 1)
    rng = np.random.default_rng(seed)
    axes = [(np.arange(nx) + 0.5) / nx] + [(np.arange(nyz) + 0.5) / nyz] * (dim - 1)
    q = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, dim)
    q += rng.uniform(-0.1, 0.1, q.shape) / nyz
    x = np.zeros((len(q), 3))
    x[:, :dim] = q
    x[:, 0] = q[:, 0] + a * np.sin(2 * np.pi * q[:, 0]) / (2 * np.pi)
    # density of the mapped lattice relative to the mean: 1 / (dx/dq)
    relative_density = 1.0 / (1 + a * np.cos(2 * np.pi * q[:, 0]))
    return x % 1.0, relative_density


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("formulation", ["disph", "ssph"])
def test_constraint_met_everywhere(dim, formulation):
    nx, nyz = (24, 8) if dim == 3 else (48, 16)
    x, rel = graded_lattice(nx, nyz, dim)
    N = len(x)
    mass = np.full(N, 1.0 / N)
    rng = np.random.default_rng(4)
    esph = mass * rng.uniform(1.0, 3.0, N)
    nngb = 50 if dim == 3 else 20
    tol = 1e-4
    lmp = S.build(x, np.zeros((N, 3)), mass, esph, dim, (1, 1, 1), pair=f"disph {formulation}",
                  nngb=nngb, fix_h_extra=f"tol {tol}", rho_guess=rel * mass * N)
    st = S.run0(lmp)
    lmp.close()
    assert st["h"].max() / st["h"].min() > 0.9 * DENSITY_RATIO ** (1 / dim)
    r = ref.evaluate(st["x"], st["v"], mass, esph, np.full(N, 5 / 3), st["h"], dim, (1, 1, 1),
                     (True,) * 3, formulation)
    assert np.abs(r["measure"] / nngb - 1).max() <= tol
    # every pair inside max(2h_i, 2h_j) was seen: counts and forces agree with O(N^2)
    assert np.array_equal(st["neighbors"].astype(int), r["neighbors"])
    assert np.abs(st["f"] - r["force"]).max() <= 1e-12 * np.abs(r["force"]).max()


def test_limit_grows_without_hmax_and_a_small_hmax_is_an_error():
    """No density guess: every particle starts at the mean spacing, and the default
    limit hgrow = 1.1 x that h is too small for the sparse side. Without hmax the
    ghost cutoff grows within the setup and the solve is that of the O(N^2) reference; an hmax below what the
    sparse side needs stops the run naming the hmax that holds it, and that one runs."""
    dim = 3
    x, rel = graded_lattice(24, 8, dim)
    N = len(x)
    mass = np.full(N, 1.0 / N)
    esph = mass * 1.5
    h_mean = 0.5 * (50 / (4 / 3 * np.pi * N)) ** (1 / 3)
    lmp = S.build(x, np.zeros((N, 3)), mass, esph, dim, (1, 1, 1), nngb=50)
    st = S.run0(lmp)
    hcap = lmp.extract_fix("h", 0, 1, 4)
    lmp.close()
    assert st["h"].max() > 1.1 * h_mean and hcap >= 1.1 * st["h"].max()
    r = ref.evaluate(st["x"], st["v"], mass, esph, np.full(N, 5 / 3), st["h"], dim, (1, 1, 1),
                     (True,) * 3, "disph")
    assert np.abs(r["measure"] / 50 - 1).max() <= 1e-4
    assert np.array_equal(st["neighbors"].astype(int), r["neighbors"])
    lmp = S.build(x, np.zeros((N, 3)), mass, esph, dim, (1, 1, 1), nngb=50, hmax=0.9 * st["h"].max())
    with pytest.raises(Exception, match=r"need a smoothing length above the limit.*give hmax >= (\S+), or "
                       r"overflow clamp") as info:
        lmp.command("run 0 post no")
    lmp.close()
    hmax = float(re.search(r"give hmax >= (\S+),", str(info.value))[1])
    lmp = S.build(x, np.zeros((N, 3)), mass, esph, dim, (1, 1, 1), nngb=50, hmax=hmax)
    st_hmax = S.run0(lmp)
    lmp.close()
    assert np.allclose(st_hmax["h"], st["h"], rtol=1e-3)


def test_h_is_reused_as_next_guess():
    """A converged h is the next step's first guess: at rest, the second solve takes
    one evaluation per particle."""
    dim = 3
    x = S.perturbed_lattice(6, dim, jitter=0.3)
    N = len(x)
    mass = np.full(N, 1.0 / N)
    lmp = S.build(x, np.zeros((N, 3)), mass, mass * 1.5, dim, (1, 1, 1), nngb=40)
    lmp.command("run 0 post no")
    first = lmp.numpy.extract_fix("h", 0, 1, 0)
    lmp.command("run 0 post no")
    second = lmp.numpy.extract_fix("h", 0, 1, 0)
    lmp.close()
    assert first > 1.5
    assert second == 1.0


def test_hmin_is_a_floor_not_a_failure():
    """With hmin above the natural h every particle sits at hmin: converged, counted
    as such, no warning."""
    dim = 3
    x = S.perturbed_lattice(6, dim, jitter=0.3)
    N = len(x)
    mass = np.full(N, 1.0 / N)
    lmp = S.build(x, np.zeros((N, 3)), mass, mass * 1.5, dim, (1, 1, 1), nngb=40,
                  fix_h_extra="hmin 0.2 hmax 0.3")
    st = S.run0(lmp)
    nonconverged = lmp.numpy.extract_fix("h", 0, 1, 1)
    lmp.close()
    assert np.all(st["h"] == 0.2)
    assert nonconverged == 0


def free_surface_square(seed=3):
    """A 12 x 12 jittered square of gas in open 2-D space: the edge particles need
    about 1.3 times the interior h (half their support is empty)."""
    x = S.perturbed_lattice(12, 2, jitter=0.2, seed=seed)
    N = len(x)
    mass = np.full(N, 1.0 / N)
    return x, mass, mass * 1.5, np.full(N, 1.0)


def test_free_surface_grows_the_limit_at_setup_and_hmax_error_says_which_hmax_holds(tmp_path):
    """The free surface needs about 1.3 x the interior h at the start, more than the
    default limit 1.1 x the estimate: the limit grows within the setup (reported
    at the end of the run) and every particle meets the constraint. With hmax the
    limit is fixed: the error gives the h needed and an hmax that holds it, and it does."""
    x, mass, esph, rho = free_surface_square()
    N = len(x)
    build = lambda extra: S.build(x, np.zeros((N, 3)), mass, esph, 2, (1, 1, 1), periodic=(False, False, True),
                                  nngb=20, rho_guess=rho, fix_h_extra=extra)
    h0 = 0.5 * np.sqrt(20 / (np.pi * N))      # the estimate from rho: V_D (2h)^D n = NNGB
    lmp = build("")
    lmp.command(f"log {tmp_path}/log.lammps")
    st = S.run0(lmp)
    lmp.close()
    ratio = st["h"].max() / h0
    assert 1.25 < ratio < 1.6
    r = ref.evaluate(st["x"], st["v"], mass, esph, np.full(N, 5 / 3), st["h"], 2, (1, 1, 1),
                     (False, False, True), "disph")
    assert np.abs(r["measure"] / 20 - 1).max() <= 1e-4
    assert re.search(r"Fix disph/h: .* ghost cutoff 2 hcap = \S+ \(grown 1 times in this run, 1 of them "
                     r"within a step\)", (tmp_path / "log.lammps").read_text())
    lmp = build(f"hmax {float(1.25 * h0)!r}")
    with pytest.raises(Exception) as info:
        lmp.command("run 0 post no")
    lmp.close()
    m = re.search(r"Fix disph/h: (\d+) particles need a smoothing length above the limit (\S+) at step 0 "
                  r"\(the largest about (\S+)\); give hmax >= (\S+), or overflow clamp", str(info.value))
    assert m, str(info.value)
    count, limit, needed, hmax = int(m[1]), *map(float, m.groups()[1:])
    assert limit == pytest.approx(1.25 * h0, rel=1e-5) and 0 < count < N
    assert needed == pytest.approx(st["h"].max(), rel=5e-2) and hmax >= 1.05 * needed
    lmp = build(f"hmax {hmax}")
    st = S.run0(lmp)
    lmp.close()
    assert st["h"].max() < hmax


def test_overflow_clamp_holds_h_at_the_limit_and_counts(tmp_path):
    """overflow clamp: the particles that need h above the limit keep h = hcap and
    the neighbors they have (N(hcap) < NNGB), counted per step (vector element
    10) and per run (11); one warning with the count, the total at the end.
    (hmax: with hgrow every run would re-derive a larger cap from the clamped h.)"""
    x, mass, esph, rho = free_surface_square()
    N = len(x)
    h0 = 0.5 * np.sqrt(20 / (np.pi * N))
    lmp = S.build(x, np.zeros((N, 3)), mass, esph, 2, (1, 1, 1), periodic=(False, False, True), nngb=20,
                  rho_guess=rho, fix_h_extra=f"hmax {float(1.2 * h0)!r} overflow clamp")
    log = tmp_path / "log.lammps"
    lmp.command(f"log {log}")
    st = S.run0(lmp)
    hcap = lmp.extract_fix("h", 0, 1, 4)
    clamped = st["h"] == hcap
    count = int(clamped.sum())
    assert 0 < count < N and lmp.extract_fix("h", 0, 1, 9) == count
    r = ref.evaluate(st["x"], st["v"], mass, esph, np.full(N, 5 / 3), st["h"], 2, (1, 1, 1),
                     (False, False, True), "disph")
    assert np.all(r["measure"][clamped] < 20)
    assert np.abs(r["measure"][~clamped] / 20 - 1).max() <= 1e-4
    assert np.array_equal(st["neighbors"][clamped].astype(int), r["neighbors"][clamped])
    assert np.all(st["grad_h_factor"][clamped] == 0.0)
    # at rest and with a tiny step, 1 setup + 3 steps solve the same particles
    lmp.command("run 3")
    assert lmp.extract_fix("h", 0, 1, 10) == 4 * count
    lmp.close()
    text = log.read_text()
    assert re.search(rf"WARNING: Fix disph/h: {count} particles need a smoothing length above the limit "
                     rf"{hcap:.6g} at step 0 \(the largest about \S+\): held at the limit with the neighbors "
                     r"they have \(overflow clamp\) \(further occurrences counted", text)
    assert (f"WARNING: Fix disph/h: {4 * count} particle-steps were held at the smoothing-length limit "
            "(overflow clamp) in this run") in text


def test_predicted_start_meets_the_same_tolerance_in_fewer_evaluations():
    """A jittered lattice in a compression wave (v_x = 0.3 sin 2 pi x): started from h
    moved along the flow (d ln h/dt from the linearised constraint, extrapolated to
    the middle of the step), the solve needs fewer evaluations
    per particle than from the previous h, and its solution meets the constraint to
    tol like the one without the prediction (O(N^2) reference); the two runs differ
    only within what the tolerance allows."""
    dim, tol, nngb, steps = 3, 1e-4, 50, 8
    x = S.perturbed_lattice(8, dim, jitter=0.3)
    N = len(x)
    mass = np.full(N, 1.0 / N)
    v = np.zeros((N, 3))
    v[:, 0] = 0.3 * np.sin(2 * np.pi * x[:, 0])
    out = {}
    for predict in ("no", "yes"):
        lmp = S.build(x, v, mass, mass * 1.5, dim, (1, 1, 1), nngb=nngb,
                      fix_h_extra=f"tol {tol} predict {predict}")
        lmp.command("timestep 0.003")
        lmp.command(f"run {steps - 1} post no")
        st = S.run0(lmp)    # the forces and sums of the last step's positions
        lmp.command("run 1 post no")
        iterations = lmp.numpy.extract_fix("h", 0, 1, 0)    # the mean of that step's solve
        lmp.close()
        r = ref.evaluate(st["x"], st["v"], mass, st["esph"], np.full(N, 5 / 3), st["h"], dim,
                         (1, 1, 1), (True,) * 3)
        assert np.abs(r["measure"] / nngb - 1).max() <= tol
        out[predict] = dict(st=st, iterations=iterations)
    assert out["yes"]["iterations"] < 0.8 * out["no"]["iterations"]
    # at the same positions the two solutions differ by at most what tol allows:
    # N ~ h^D gives |dh/h| <~ 2 tol / D
    assert np.allclose(out["yes"]["st"]["x"], out["no"]["st"]["x"], rtol=0, atol=1e-6)
    dh = np.abs(out["yes"]["st"]["h"] / out["no"]["st"]["h"] - 1)
    assert dh.max() <= 2.5 * tol / dim
