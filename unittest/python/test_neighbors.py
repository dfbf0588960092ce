"""The variable-support neighbor list at a 100:1 density contrast in 3-D: no pair
inside max(2h_i, 2h_j) is missed, and the list holds at most twice the pairs that
interact; also built by 2 OpenMP threads."""
import numpy as np
import pytest
from scipy.spatial import cKDTree

import sph_setup as S
from mpi_run import lmp_mpi, ranks

CONTRAST = 100.0


def two_slabs(n_sparse, seed=8):
    """Uniform random particles: x < 0.5 at 100x the number density of x > 0.5."""
    rng = np.random.default_rng(seed)
    n_dense = int(CONTRAST * n_sparse)
    dense = rng.uniform(0, 1, (n_dense, 3)) * [0.5, 1, 1]
    sparse = rng.uniform(0, 1, (n_sparse, 3)) * [0.5, 1, 1] + [0.5, 0, 0]
    x = np.r_[dense, sparse]
    number_density = np.r_[np.full(n_dense, 2 * n_dense), np.full(n_sparse, 2 * n_sparse)]
    return x, number_density


def brute_force_pairs(x, h, box):
    """Brute force with a k-d tree over the periodic box, A = {(i, j != i): r_ij < 2h_i}:
    the members of A per particle plus one (itself), and the number of ordered pairs
    with r < max(2h_i, 2h_j) = |A| + |A^T| - |A and A^T|."""
    dim = len(box)
    x = x[:, :dim]
    tree = cKDTree(x, boxsize=box)
    support = 2 * h
    found = tree.query_ball_point(x, support)
    counts = np.array([len(f) for f in found])
    I = np.repeat(np.arange(len(x)), counts)
    J = np.concatenate(found)
    keep = I != J
    I, J = I[keep], J[keep]
    d = x[I] - x[J]
    d -= np.round(d / box) * box
    r = np.sqrt((d**2).sum(1))
    return counts, 2 * len(I) - np.count_nonzero(r < support[J])


def test_no_missed_pairs_and_tight_list_at_100_to_1():
    x, n = two_slabs(600)
    N = len(x)
    mass = np.full(N, 1.0 / N)
    lmp = S.build(x, np.zeros((N, 3)), mass, mass * 1.0, 3, (1, 1, 1), nngb=50,
                  rho_guess=n * mass, fix_h_extra="hgrow 1.5")
    lmp.command("neighbor 0.002 bin")
    st = S.run0(lmp)
    list_per_particle = lmp.numpy.extract_fix("h", 0, 1, 5)
    interacting_per_particle = lmp.numpy.extract_fix("h", 0, 1, 6)
    lmp.close()
    h = st["h"]
    assert h.max() / h.min() > 0.8 * CONTRAST ** (1 / 3)

    counts, interacting_ordered = brute_force_pairs(st["x"], h, np.ones(3))
    assert np.array_equal(st["neighbors"].astype(int), counts - 1)
    assert round(interacting_per_particle * N) == interacting_ordered

    ratio = list_per_particle / interacting_per_particle
    print(f"N={N} list/interacting = {list_per_particle:.1f}/{interacting_per_particle:.1f} = {ratio:.2f}")
    assert ratio <= 2.0


@pytest.mark.parametrize("dim,threads", [(2, 1), (3, 1), (3, 2)])
def test_no_missed_pairs_at_a_power_of_two_density_ratio(dim, threads):
    """Two lattices whose smoothing lengths differ by exactly 2 (densities 2^D : 1, as
    in the Sod tube): each population sits at the centre of a list level, and
    the pairs across the interface, where the levels meet, are all found."""
    dense = S.perturbed_lattice(24, dim, jitter=0.1)
    sparse = S.perturbed_lattice(12, dim, jitter=0.1, seed=2)
    dense, sparse = dense[dense[:, 0] < 0.5], sparse[sparse[:, 0] >= 0.5]
    x = np.r_[dense, sparse]
    N = len(x)
    mass = np.full(N, 1.0 / N)
    number_density = np.r_[np.full(len(dense), 24.0**dim), np.full(len(sparse), 12.0**dim)]
    lmp = S.build(x, np.zeros((N, 3)), mass, mass * 1.0, dim, (1, 1, 1),
                  rho_guess=number_density * mass, threads=threads)
    lmp.command("neighbor 0.002 bin")
    st = S.run0(lmp)
    interacting_per_particle = lmp.numpy.extract_fix("h", 0, 1, 6)
    lmp.close()
    h = st["h"]
    assert 1.8 < np.median(h[len(dense):]) / np.median(h[:len(dense)]) < 2.2
    counts, interacting_ordered = brute_force_pairs(st["x"], h, np.ones(dim))
    assert np.array_equal(st["neighbors"].astype(int), counts - 1)
    assert round(interacting_per_particle * N) == interacting_ordered


@pytest.mark.parametrize("threads", [1, 2])
def test_reused_list_misses_no_pair_over_many_steps_of_a_moving_gas(threads):
    """The list kept over steps (rebuilt only when LAMMPS reneighbors or its own
    skin test fails) on a jittered lattice with random velocities: at every step
    the neighbors inside 2h_i and the pairs inside max(2h_i, 2h_j) are those of a
    brute-force search, while the list is built on fewer than half the steps."""
    rng = np.random.default_rng(5)
    x = S.perturbed_lattice(10, 3, jitter=0.4, seed=5)
    N = len(x)
    v = rng.normal(0, 0.5, (N, 3))
    mass = np.full(N, 1.0 / N)
    esph = mass * rng.uniform(0.5, 2.0, N)
    lmp = S.build(x, v, mass, esph, 3, (1, 1, 1), nngb=40, threads=threads)
    h0 = 0.5 * (40 / (4 / 3 * np.pi * N)) ** (1 / 3)
    # a skin of h0/2: the fastest particles (~2 in these units) move 0.1 h0 a step
    lmp.commands_string(f"neighbor {0.5 * h0!r} bin\ntimestep {0.05 * h0!r}\n"
                        "dump probe all custom 1 /dev/null c_state[1]")
    lmp.command("run 0 post no")
    steps, builds_before = 40, lmp.numpy.extract_fix("h", 0, 1, 12)
    for step in range(steps):
        lmp.command("run 1 pre no post no")
        st = S.state(lmp)
        # (positions are wrapped into the box only when LAMMPS reneighbors)
        counts, interacting_ordered = brute_force_pairs(st["x"] % 1.0, st["h"], np.ones(3))
        assert np.array_equal(st["neighbors"].astype(int), counts - 1), f"step {step}"
        assert round(lmp.numpy.extract_fix("h", 0, 1, 6) * N) == interacting_ordered, f"step {step}"
    builds = lmp.numpy.extract_fix("h", 0, 1, 12) - builds_before
    moved = np.abs(st["x"] - x - np.round(st["x"] - x)).max()
    lmp.close()
    print(f"{builds:.0f} list builds in {steps} steps, largest displacement {moved / h0:.2f} h0")
    # four times the budget of the skin test (skin + margin): a list never rebuilt
    # would miss pairs
    assert moved > 1.5 * h0
    assert 2 <= builds < steps / 2


def test_reused_list_misses_no_pair_on_two_ranks(tmp_path):
    """The moving gas of the test above on 2 MPI ranks, 40 steps in one run: the
    lists of each rank are kept over steps and reach ghost atoms of the other rank
    (the ghost cutoff 2 hcap + skin, hcap = hgrow x the largest h); at every step
    the neighbors inside 2h_i and the pairs inside max(2h_i, 2h_j) are those of a
    brute-force search over all particles, with the list built on fewer than half
    the steps."""
    S.write_random_gas(tmp_path, 10, seed=5)
    N = 1000
    h0 = 0.5 * (40 / (4 / 3 * np.pi * N)) ** (1 / 3)
    steps = 40
    log = lmp_mpi(2, f"""
units lj
atom_style sph
atom_modify map array
read_data gas.data
pair_style disph disph
pair_coeff * * {5 / 3!r}
fix h all disph/h 40
fix integrate all sph
compute state all disph/atom
neighbor {0.5 * h0!r} bin
neigh_modify every 1 delay 0 check yes
timestep {0.05 * h0!r}
thermo_style custom step f_h[7] f_h[13]
thermo_modify format float %.17g
thermo 1
dump steps all custom 1 steps.dump id x y z c_state[1] c_state[12]
dump_modify steps sort id format float %.17g
run {steps}
""", str(tmp_path))
    assert ranks(log) == 2
    rows = [line.split() for line in log.splitlines()]
    rows = [[float(w) for w in r] for r in rows if len(r) == 3 and r[0].isdigit()]
    assert [int(r[0]) for r in rows] == list(range(steps + 1))
    lines = (tmp_path / "steps.dump").read_text().splitlines()
    start = 0
    for step in range(steps + 1):
        assert int(lines[start + 1]) == step and int(lines[start + 3]) == N
        snap = np.array([[float(w) for w in line.split()] for line in lines[start + 9:start + 9 + N]])
        start += 9 + N
        counts, interacting_ordered = brute_force_pairs(snap[:, 1:4] % 1.0, snap[:, 4], np.ones(3))
        assert np.array_equal(snap[:, 5].astype(int), counts - 1), f"step {step}"
        assert round(rows[step][1] * N) == interacting_ordered, f"step {step}"
    # the particles moved over four times the skin + margin budget of one list
    first = np.array([[float(w) for w in line.split()] for line in lines[9:9 + N]])
    d = snap[:, 1:4] - first[:, 1:4]
    assert np.abs(d - np.round(d)).max() > 1.5 * h0
    builds = rows[-1][2]
    assert 2 <= builds < steps / 2
