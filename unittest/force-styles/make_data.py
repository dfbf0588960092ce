"""Writes tests/data.sph (atom_style sph) and tests/data.sph_charge (atom_style
hybrid sph charge, zero charges: pair grav/long sets them from the masses), the atoms of the force-style tests: 125 particles of two
types (masses 1 and 2) on a 5^3 lattice of a periodic box of side 5, jittered by
0.3 of the spacing, with random velocities and internal energies, so that every
term of the pair styles (pressure gradient, viscosity of approaching pairs, the
switch, two gammas) is exercised and no two neighborhoods are alike.

    .venv/bin/python unittest/force-styles/make_data.py
"""
import os

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))


def main():
    rng = np.random.default_rng(20261217)
    n = 5
    q = (np.arange(n) + 0.5)
    x = np.stack(np.meshgrid(q, q, q, indexing="ij"), -1).reshape(-1, 3)
    x += 0.3 * rng.uniform(-0.5, 0.5, x.shape)
    types = rng.integers(1, 3, len(x))
    v = rng.normal(0.0, 0.3, x.shape)
    u = rng.uniform(0.5, 2.0, len(x))
    mass = {1: 1.0, 2: 2.0}
    lines = ["SPH-DI force-style test gas (unittest/force-styles/make_data.py)", "",
             f"{len(x)} atoms", "2 atom types", "",
             f"0.0 {n:.1f} xlo xhi", f"0.0 {n:.1f} ylo yhi", f"0.0 {n:.1f} zlo zhi", "",
             "Masses", ""] + [f"{t} {m!r}" for t, m in mass.items()] + [""]
    # atom_style sph: id type rho esph cv x y z (esph is the energy m u)
    header = lines
    lines = header + ["Atoms # sph", ""] + [f"{i + 1} {t} 1.0 {float(mass[t] * u[i])!r} 1.0 {float(x[i, 0])!r} {float(x[i, 1])!r} {float(x[i, 2])!r}"
              for i, t in enumerate(types.tolist())]
    velocities = ["", "Velocities", ""]
    velocities += [f"{i + 1} {float(v[i, 0])!r} {float(v[i, 1])!r} {float(v[i, 2])!r}" for i in range(len(x))]
    with open(os.path.join(HERE, "tests", "data.sph"), "w") as f:
        f.write("\n".join(lines + velocities) + "\n")
    # atom_style hybrid sph charge: id type x y z rho esph cv q
    hybrid = header + ["Atoms # hybrid", ""]
    hybrid += [f"{i + 1} {t} {float(x[i, 0])!r} {float(x[i, 1])!r} {float(x[i, 2])!r} 1.0 "
               f"{float(mass[t] * u[i])!r} 1.0 0.0" for i, t in enumerate(types.tolist())]
    with open(os.path.join(HERE, "tests", "data.sph_charge"), "w") as f:
        f.write("\n".join(hybrid + velocities) + "\n")


if __name__ == "__main__":
    main()
