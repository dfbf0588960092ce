"""Self-gravity for SPH-DI: slow reference sums and the Evrard collapse.

* :func:`softened_S`, :func:`softened_K`: the spline softening of pair grav/cut and
  grav/long (doc/pair_grav_long.rst), written out again here for the references.
* :func:`direct_gravity`: softened gravity of an isolated system by direct N^2 sum.
* :func:`ewald_gravity`: softened gravity in a periodic box by Ewald summation, with
  the k = 0 term dropped (a uniform neutralising background, as PPPM does).
* :func:`evrard_input`, :func:`run_evrard`: the Evrard (1988) collapse of a cold
  gas sphere, M = R = G = 1, rho = 1/(2 pi r), u = 0.05 (the particles:
  :func:`sphdi.scenes.evrard`).

Command line (full-size run with plots, not part of the CI tests)::

    python -m sphdi gravity evrard --n 20000 --t 3 --out out/gravity
    python -m sphdi gravity plot --out out/gravity [RUN_DIR ...]

runs DISPH and SSPH and writes ``out/gravity/evrard_<scheme>/`` (data, input,
log) and ``out/gravity/evrard_energy.png`` / ``evrard_summary.json`` (kinetic,
thermal, potential and total energy, the time of maximum compression); ``plot``
redraws them from the logs of earlier runs. ``--integrator "bins 8 limiter 2
forces active"`` integrates with fix disph/kdk (individual time steps) instead
of fix sph + fix disph/dt; :func:`radial_profiles` gives the shell profiles of
the final state.
"""
import argparse
import dataclasses
import json
import os
import sys

import numpy as np

from . import analysis, lammps_data, run
from .scenes.evrard import GAMMA, evrard

# ---------------------------------------------------------------------------
# Softening kernel (GADGET-2 spline, support h: Newtonian for r >= h)
# ---------------------------------------------------------------------------


def softened_S(r, h):
    """Softened 1/r: the pair energy is -G m_i m_j S(r, h)."""
    r = np.asarray(r, float)
    h = np.broadcast_to(np.asarray(h, float), r.shape)
    out = np.empty_like(r)
    far = ~(r < h)
    out[far] = 1.0 / r[far]
    near = ~far
    hn = h[near]
    u = r[near] / hn
    inner = u < 0.5
    val = np.where(
        inner,
        14 / 5 - 16 / 3 * u**2 + 48 / 5 * u**4 - 32 / 5 * u**5,
        16 / 5 - 1 / (15 * np.where(u > 0, u, 1)) - 32 / 3 * u**2 + 16 * u**3 - 48 / 5 * u**4
        + 32 / 15 * u**5)
    out[near] = val / hn
    return out


def softened_K(r, h):
    """Softened 1/r^3: the force on i is -G m_i m_j K(r, h) (x_i - x_j)."""
    r = np.asarray(r, float)
    h = np.broadcast_to(np.asarray(h, float), r.shape)
    out = np.empty_like(r)
    far = ~(r < h)
    out[far] = 1.0 / r[far] ** 3
    near = ~far
    hn = h[near]
    u = r[near] / hn
    inner = u < 0.5
    us = np.where(u > 0, u, 1)
    val = np.where(inner, 32 / 3 - 192 / 5 * u**2 + 32 * u**3,
                   64 / 3 - 48 * u + 192 / 5 * u**2 - 32 / 3 * u**3 - 1 / (15 * us**3))
    out[near] = val / hn**3
    return out


def pair_softening(types, soft_per_type, mix="geometric"):
    """(N, N) softening lengths from per-type values, mixed like LAMMPS' pair_modify mix."""
    h = np.asarray([soft_per_type[int(t)] for t in types], float)
    if mix == "geometric":
        return np.sqrt(np.outer(h, h))
    if mix == "arithmetic":
        return 0.5 * (h[:, None] + h[None, :])
    raise ValueError(f"unknown mixing {mix!r}")


# ---------------------------------------------------------------------------
# Reference sums
# ---------------------------------------------------------------------------


def direct_gravity(x, m, G, h):
    """Forces (N, 3) and potential energy of an isolated system, all pairs once.

    h: scalar or (N, N) softening lengths."""
    x = np.asarray(x, float)
    m = np.asarray(m, float)
    n = len(m)
    d = x[:, None, :] - x[None, :, :]
    r = np.sqrt((d**2).sum(-1))
    hm = np.broadcast_to(np.asarray(h, float), (n, n))
    off = ~np.eye(n, dtype=bool)
    K = np.zeros((n, n))
    S = np.zeros((n, n))
    K[off] = softened_K(r[off], hm[off])
    S[off] = softened_S(r[off], hm[off])
    mm = G * m[:, None] * m[None, :]
    f = -np.einsum("ij,ijk->ik", mm * K, d)
    energy = -0.5 * (mm * S).sum()
    return f, energy


def ewald_gravity(x, m, box, G, h, alpha=None, images=2, kmax=None):
    """Forces (N, 3) and energy of softened gravity in the periodic box ``box``
    (three edge lengths), by Ewald summation of -G m_i m_j / r over all images,
    with the k = 0 term dropped (uniform background of density -sum(m)/V, whose
    energy -pi (sum m)^2 / (2 V alpha^2) is included, as in PPPM), plus the
    softening correction -G m_i m_j [S(r, h) - 1/r] for the minimum-image pairs
    closer than h (h must be below half the box).

    Converged to ~1e-12 with the defaults (alpha = 4/min(box), 5^3 real-space
    image cells, |k| up to 12 alpha)."""
    x = np.asarray(x, float)
    q = np.asarray(m, float)
    L = np.asarray(box, float)
    n = len(q)
    V = float(np.prod(L))
    alpha = 4.0 / L.min() if alpha is None else alpha
    hm = np.broadcast_to(np.asarray(h, float), (n, n))
    if np.any(hm >= 0.5 * L.min()):
        raise ValueError("softening must be below half the box for the minimum-image correction")
    from scipy.special import erfc

    d0 = x[:, None, :] - x[None, :, :]
    # real space, all images within +-images cells
    f = np.zeros((n, 3))
    e_real = 0.0
    rng = range(-images, images + 1)
    for a in rng:
        for b in rng:
            for c in rng:
                shift = np.array([a, b, c]) * L
                d = d0 + shift
                r = np.sqrt((d**2).sum(-1))
                if a == b == c == 0:
                    mask = ~np.eye(n, dtype=bool)
                else:
                    mask = np.ones((n, n), dtype=bool)
                rr = np.where(mask, r, 1.0)
                er = np.where(mask, erfc(alpha * rr) / rr, 0.0)
                fk = np.where(mask, (erfc(alpha * rr) + 2 * alpha / np.sqrt(np.pi) * rr
                                     * np.exp(-(alpha * rr) ** 2)) / rr**3, 0.0)
                qq = q[:, None] * q[None, :]
                e_real += 0.5 * (qq * er).sum()
                f += np.einsum("ij,ijk->ik", qq * fk, d)
    # reciprocal space
    if kmax is None:
        kmax = 12.0 * alpha
    nmax = np.ceil(kmax * L / (2 * np.pi)).astype(int)
    grids = np.meshgrid(*[np.arange(-k, k + 1) for k in nmax], indexing="ij")
    nvec = np.stack([g.ravel() for g in grids], -1)
    nvec = nvec[np.any(nvec != 0, axis=1)]
    kvec = 2 * np.pi * nvec / L
    k2 = (kvec**2).sum(-1)
    keep = k2 <= kmax**2
    kvec, k2 = kvec[keep], k2[keep]
    A = np.exp(-k2 / (4 * alpha**2)) / k2
    phase = x @ kvec.T                        # (N, K)
    cos, sin = np.cos(phase), np.sin(phase)
    C = q @ cos
    Sn = q @ sin
    e_recip = 2 * np.pi / V * (A * (C**2 + Sn**2)).sum()
    # F_i = (4 pi q_i / V) sum_k A k [sin(k.x_i) C - cos(k.x_i) S]
    w = A[None, :] * (sin * C[None, :] - cos * Sn[None, :])
    f += 4 * np.pi / V * q[:, None] * (w @ kvec)
    e_self = -alpha / np.sqrt(np.pi) * (q**2).sum()
    e_bg = -np.pi * q.sum() ** 2 / (2 * V * alpha**2)
    energy = e_real + e_recip + e_self + e_bg
    # gravity: attraction, prefactor G
    f *= -G
    energy *= -G
    # softening correction on minimum-image pairs
    dmin = d0 - L * np.round(d0 / L)
    r = np.sqrt((dmin**2).sum(-1))
    near = (r < hm) & ~np.eye(n, dtype=bool)
    if near.any():
        i, j = np.nonzero(near)
        mm = G * q[i] * q[j]
        dK = softened_K(r[i, j], hm[i, j]) - 1.0 / r[i, j] ** 3
        dS = softened_S(r[i, j], hm[i, j]) - 1.0 / r[i, j]
        np.add.at(f, i, -(mm * dK)[:, None] * dmin[i, j])
        energy += -0.5 * (mm * dS).sum()
    return f, energy


# ---------------------------------------------------------------------------
# Gravity in an input script (run.Options.gravity and the Evrard collapse)
# ---------------------------------------------------------------------------


@dataclasses.dataclass
class Gravity:
    """Softened self-gravity added to pair disph (``run.Options(gravity=Gravity(...))``).

    Attributes
    ----------
    softening : float
        Softening length h of pair grav/cut or grav/long (Newtonian for r >= h).
    style : str
        "cut": pair grav/cut, a direct sum over the pairs within ``cutoff``;
        "long": pair grav/long with a kspace solver for the long-range part.
    G : float
        Gravitational constant.
    cutoff : float or None
        "cut": the pairs summed (None: 1000, every pair of a compact system);
        "long": the real-space cutoff of the split (None: max(4 softening, 0.2)).
    kspace : str
        Solver of "long": "pppm" (periodic boxes) or "msm" (open or periodic).
    accuracy : float
        Absolute RMS force accuracy of the kspace solver (force units).
    kspace_modify : str
        Further kspace_modify keywords (MSM always gets cutoff/adjust no, so
        the real-space cutoff is the one given).
    """

    softening: float
    style: str = "cut"
    G: float = 1.0
    cutoff: float = None
    kspace: str = "pppm"
    accuracy: float = 1e-5
    kspace_modify: str = ""

    def real_space_cutoff(self):
        if self.cutoff is not None:
            return float(self.cutoff)
        return 1000.0 if self.style == "cut" else max(4.0 * self.softening, 0.2)


def pair_block(sph, gammas, gravity):
    """The pair and kspace lines of pair disph plus ``gravity`` (a :class:`Gravity`)
    as pair_style hybrid/overlay; ``sph`` is the disph sub-style
    (:func:`disph_substyle`), ``gammas`` {type: gamma}."""
    if gravity.style not in ("cut", "long"):
        raise ValueError(f"Gravity style must be 'cut' or 'long', not {gravity.style!r}")
    style = f"grav/{gravity.style}"
    text = (f"pair_style hybrid/overlay {sph} {style} {gravity.G!r} {float(gravity.softening)!r} "
            f"{gravity.real_space_cutoff()!r}\n"
            + run.gamma_coeffs(gammas, "disph") + f"pair_coeff * * {style}\n")
    if gravity.style == "cut":
        return text
    if gravity.kspace not in ("pppm", "msm"):
        raise ValueError(f"Gravity kspace must be 'pppm' or 'msm', not {gravity.kspace!r}")
    text += f"pair_modify table 0\nkspace_style {gravity.kspace} {gravity.accuracy!r}\n"
    if gravity.kspace == "msm":
        # MSM would otherwise move the real-space cutoff to suit its grid
        text += f"kspace_modify cutoff/adjust no {gravity.kspace_modify}\n"
    elif gravity.kspace_modify:
        text += f"kspace_modify {gravity.kspace_modify}\n"
    return text


def neigh_keywords(gravity, n):
    """neigh_modify keywords a run of ``n`` particles with ``gravity`` needs: a
    direct sum puts every particle in every neighbor list."""
    if gravity.style != "cut":
        return ""
    return f" one {n + 100} page {max(100000, 20 * (n + 100))}"


# ---------------------------------------------------------------------------
# Evrard collapse
# ---------------------------------------------------------------------------


def disph_substyle(scheme, keywords=""):
    """Pair disph with its arguments as a sub-style of pair_style hybrid/overlay.

    Pair hybrid ends a sub-style's argument list at the next word that is a pair
    style name, and the formulation word ``disph`` is one, so DISPH is given
    without it (the default formulation of pair disph): ``disph viscosity 1 2``;
    SSPH as ``disph ssph viscosity 1 2``."""
    words = ["disph"] + ([] if scheme == "disph" else [scheme]) + ([keywords] if keywords else [])
    return " ".join(words)


def evrard_input(scheme="disph", softening=0.05, cutoff=None, accuracy=None, nngb=50,
                 box_half=4.0, t_end=3.0, cfl=0.3, viscosity=(1.0, 2.0), switch="balsara",
                 data_file="evrard.data", thermo_dt=0.05, n=4000, hmax=None, gravity="msm",
                 msm_modify="", skin=None, dt_keywords="", integrator=None, thermo_every=50):
    """The LAMMPS input of the Evrard collapse: pair disph (``scheme`` disph or ssph)
    with gravity by pair grav/cut over all pairs (``gravity="direct"``, exact) or
    by pair grav/long + kspace_style msm (``gravity="msm"``), in an open box of
    half edge ``box_half``; thermo rows every ``thermo_dt`` up to ``t_end``, and
    the particles at ``t_end`` in ``final.dump`` (:func:`radial_profiles`).

    integrator: None for fix sph + fix disph/dt ``cfl`` (with ``dt_keywords``);
    else the keywords of fix disph/kdk (``cfl`` and ``tend t_end`` added, e.g.
    "bins 8 limiter 2 forces active"), one run to ``t_end`` with thermo rows every
    ``thermo_every`` sub-steps (with its particle-updates and sub-steps: the energy
    of a thermo step is tallied for every pair, so rare rows keep the savings of
    forces active).

    accuracy: absolute RMS force accuracy of MSM (force units); default
    1e-4 * G M m / R^2 with m = 1/n (1e-4 of the initial gravitational force on a
    particle, which is m G M(r)/r^2 = m at every radius). hmax: the h limit of
    fix disph/h (outer particles of the expanding envelope need large h)."""
    if accuracy is None:
        accuracy = 1e-4 / n
    if hmax is None:
        # the outermost particles are flung out after the bounce and end up nearly
        # alone: their h grows to the distance to the bulk of the gas (fix disph/h
        # allows a support 2 hmax up to twice the box edge)
        hmax = min(10.0, 2.0 * box_half)
    if skin is None:
        # a direct sum has every pair in the list anyway: fewer rebuilds pay
        skin = (0.3 if gravity == "direct" else 0.1) * softening
    alpha, beta = viscosity
    sph = disph_substyle(scheme, f"viscosity {alpha} {beta} switch {switch}")
    if gravity not in ("direct", "msm"):
        raise ValueError(f"gravity must be 'direct' or 'msm', not {gravity!r}")
    field = (Gravity(softening, style="cut", cutoff=cutoff) if gravity == "direct" else
             Gravity(softening, style="long", cutoff=cutoff, kspace="msm", accuracy=accuracy,
                     kspace_modify=msm_modify))
    grav = pair_block(sph, {1: GAMMA}, field)
    neigh_extra = neigh_keywords(field, n)
    if integrator is None:
        integrate = f"fix integrate all sph\nfix dt all disph/dt {cfl}{(' ' + dt_keywords) if dt_keywords else ''}"
        counters = ""
    elif dt_keywords:
        raise ValueError(f"dt_keywords {dt_keywords!r} are keywords of fix disph/dt, which "
                         "fix disph/kdk replaces: give them in integrator")
    else:
        integrate = f"fix integrate all disph/kdk cfl {cfl!r} tend {t_end!r} {integrator}"
        counters = " f_integrate[1] f_integrate[2]"
    lines = f"""# SPH-DI: Evrard collapse, {scheme}, softened self-gravity ({gravity})
units lj
atom_style hybrid sph charge
atom_modify map array
boundary f f f
read_data {data_file}
{grav}fix h all disph/h {nngb} hmax {hmax!r}
{integrate}
compute st all disph/atom
compute rhomax all reduce max c_st[4]
variable radius atom sqrt(x*x+y*y+z*z)
compute rout all reduce max v_radius
variable t equal time
thermo_style custom step v_t dt ke evdwl ecoul elong pe etotal c_rhomax c_rout{counters}
thermo_modify norm no flush yes lost error format float %.12g
neighbor {skin!r} {"nsq" if gravity == "direct" else "bin"}
neigh_modify every 1 delay 0 check yes{neigh_extra}
timestep 1e-4
"""
    if integrator is not None:
        lines += f"thermo {thermo_every}\nrun 100000000 post no\n"
    # thermo output every thermo_dt of simulated time
    k = 1
    t = thermo_dt
    while integrator is None and t <= t_end + 1e-12:
        lines += f"fix stop all halt 1 v_t >= {t!r} error continue\nrun 100000000 post no\nunfix stop\n"
        # fix halt stops before the thermo output of its last step: print that state
        lines += "run 0 post no\n"
        k += 1
        t = k * thermo_dt
    if integrator is None and t_end < thermo_dt:
        return lines    # no run yet (a set-up only): compute st cannot be dumped
    return lines + f"write_dump all custom final.dump id x y z vx vy vz mass {DUMP_COLUMNS}\n"


THERMO_NAMES = ["step", "time", "dt", "ke", "ethermal", "ecoul", "elong", "pe", "etotal", "rhomax",
                "rmax"]
# the density and specific energy of compute disph/atom, named
DUMP_COLUMNS = ("c_st[4] c_st[5] modify sort id format float %.17g "
                "colname c_st[4] rho colname c_st[5] u")


def parse_thermo(log_text, counters=False):
    """Thermo rows (step v_t dt ke evdwl ecoul elong pe etotal c_rhomax c_rout, with
    ``counters`` also fix disph/kdk's particle-updates and sub-steps) of a log."""
    names = THERMO_NAMES + (["updates", "substeps"] if counters else [])
    out = run.parse_thermo(log_text, names)
    if out:
        out["egrav"] = out["ecoul"] + out["elong"]
    return out


def radial_profiles(dump_path, edges, gamma=GAMMA):
    """The mean density, entropic function A = (gamma - 1) u / rho^(gamma - 1) and
    radial velocity in the shells ``edges`` of the radius (about the centre of mass)
    of a dump written by :func:`evrard_input`: {"r": centres, "rho", "A", "vr"}."""
    snap = lammps_data.read_dump(dump_path)[-1]
    x = np.stack([snap["x"], snap["y"], snap["z"]], axis=1)
    v = np.stack([snap["vx"], snap["vy"], snap["vz"]], axis=1)
    m = snap["mass"]
    x = x - (m[:, None] * x).sum(axis=0) / m.sum()
    r = np.linalg.norm(x, axis=1)
    vr = np.einsum("ij,ij->i", x, v) / np.maximum(r, 1e-300)
    out = {}
    for name, q in (("rho", snap["rho"]), ("A", (gamma - 1.0) * snap["u"] / snap["rho"] ** (gamma - 1.0)),
                    ("vr", vr)):
        out["r"], out[name] = analysis.binned(r, q, edges)
    return out


def run_evrard(workdir, n=4000, scheme="disph", nprocs=1, seed=1, executable=None, **kwargs):
    """Write data + input into workdir, run LAMMPS, return the thermo columns.

    nprocs = 1 without ``executable`` runs in this process; otherwise
    ``[mpirun -np nprocs] executable`` (default: this environment's lmp)."""
    os.makedirs(workdir, exist_ok=True)
    # open box that holds the envelope up to t = 3 (outermost particles at r ~ 6);
    # MSM's grid covers the box, so it gets a smaller one by default
    box_half = kwargs.pop("box_half", 8.0 if kwargs.get("gravity", "msm") == "direct" else 4.0)
    scene = evrard(n, seed=seed, box_half=box_half)
    lammps_data.write_data(os.path.join(workdir, "evrard.data"), scene, "Evrard collapse",
                           atom_style="hybrid sph charge")
    script = evrard_input(scheme, n=scene.n, box_half=box_half, **kwargs)
    with open(os.path.join(workdir, "in.evrard"), "w") as fh:
        fh.write(script)
    wall = run.execute("in.evrard", workdir, nprocs, executable)
    with open(os.path.join(workdir, "log.lammps")) as fh:
        thermo = parse_thermo(fh.read(), counters=kwargs.get("integrator") is not None)
    thermo["wall"] = wall
    thermo["n"] = scene.n
    return thermo


def max_compression_time(thermo):
    """Time of the minimum of the potential energy (maximum compression)."""
    return float(thermo["time"][np.argmin(thermo["egrav"])])


def _plot(results, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(results), figsize=(6 * len(results), 4.5), squeeze=False)
    for ax, (scheme, th) in zip(axes[0], results.items()):
        t = th["time"]
        ax.plot(t, th["ke"], label="kinetic")
        ax.plot(t, th["ethermal"], label="thermal")
        ax.plot(t, th["egrav"], label="potential")
        ax.plot(t, th["etotal"], "k", label="total")
        ax.axvline(max_compression_time(th), color="grey", ls=":", label="max compression")
        ax.set_xlabel("t")
        ax.set_ylabel("energy")
        ax.set_title(f"Evrard collapse, {scheme}, N = {th['n']}, "
                     f"|dE|/E = {100 * analysis.energy_error(th):.2f}%")
        ax.legend(loc="center right", fontsize="small")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def parser():
    """The argument parser of ``python -m sphdi gravity`` (or ``python -m sphdi.gravity``)."""
    p = argparse.ArgumentParser(prog="python -m sphdi gravity",
                                description="SPH-DI self-gravity: the Evrard collapse")
    sub = p.add_subparsers(dest="command", required=True)
    e = sub.add_parser("evrard", help="run the Evrard collapse with DISPH and SSPH")
    e.add_argument("--n", type=int, default=20000, help="number of particles (about)")
    e.add_argument("--t", type=float, default=3.0, help="end time")
    e.add_argument("--softening", type=float, default=None,
                   help="softening length h (default 0.05 (20000/n)^(1/3))")
    e.add_argument("--gravity", choices=["direct", "msm"], default="direct",
                   help="direct: pair grav/cut over all pairs (exact); msm: grav/long + MSM")
    e.add_argument("--schemes", default="disph,ssph", help="comma-separated schemes of pair disph (default disph,ssph)")
    e.add_argument("--np", type=int, default=1, help="MPI ranks")
    e.add_argument("--executable", default=None, help="LAMMPS binary (default: this lmp)")
    e.add_argument("--cfl", type=float, default=0.3,
                   help="Courant number of fix disph/dt or fix disph/kdk (default 0.3)")
    e.add_argument("--dt-keywords", default="", help="extra keywords of fix disph/dt")
    e.add_argument("--integrator", default=None,
                   help="fix disph/kdk with these keywords instead of fix sph + fix disph/dt "
                        "(e.g. 'bins 8 limiter 2 forces active'; '' for one step for all)")
    e.add_argument("--out", default="out/gravity", help="directory of the runs, plot and summary")
    pl = sub.add_parser("plot", help="plots and summary from the logs of earlier runs")
    pl.add_argument("--out", default="out/gravity", help="directory of the plot and summary")
    pl.add_argument("dirs", nargs="*", help="run directories (default: OUT/evrard_*)")
    return p


def main(argv=None):
    args = parser().parse_args(argv)
    if args.command == "plot":
        import glob

        dirs = args.dirs or sorted(d for d in glob.glob(os.path.join(args.out, "evrard_*"))
                                   if os.path.isdir(d))
        results = {}
        for d in dirs:
            with open(os.path.join(d, "log.lammps")) as fh:
                th = parse_thermo(fh.read())
            with open(os.path.join(d, "evrard.data")) as fh:
                fh.readline()
                fh.readline()
                th["n"] = int(fh.readline().split()[0])
            th["wall"] = None
            results[os.path.basename(d).replace("evrard_", "")] = th
        _write_outputs(results, args.out, {})
        return 0
    if args.command == "evrard":
        soft = args.softening or 0.05 * (20000 / args.n) ** (1 / 3)
        results = {}
        for scheme in args.schemes.split(","):
            th = run_evrard(os.path.join(args.out, f"evrard_{scheme}"), n=args.n, scheme=scheme,
                            nprocs=args.np, executable=args.executable, softening=soft,
                            t_end=args.t, gravity=args.gravity, dt_keywords=args.dt_keywords,
                            integrator=args.integrator, cfl=args.cfl)
            results[scheme] = th
            print(f"{scheme}: N = {th['n']}, {int(th['step'][-1])} steps, wall {th['wall']:.0f} s, "
                  f"energy drift {100 * analysis.energy_error(th):.3f}%, max compression at t = "
                  f"{max_compression_time(th):.3f}", flush=True)
        _write_outputs(results, args.out, {"softening": soft, "gravity": args.gravity})
    return 0


def _write_outputs(results, out, extra):
    os.makedirs(out, exist_ok=True)
    _plot(results, os.path.join(out, "evrard_energy.png"))
    summary = {s: dict({"n": int(th["n"]), "steps": int(th["step"][-1]), "wall_s": th["wall"],
                        "energy_drift": analysis.energy_error(th),
                        "t_max_compression": max_compression_time(th),
                        "e_total_initial": float(th["etotal"][0]),
                        "e_total_final": float(th["etotal"][-1]),
                        "t_end": float(th["time"][-1]),
                        "e_thermal_max": float(th["ethermal"].max()),
                        "r_max_final": float(th["rmax"][-1])}, **extra)
               for s, th in results.items()}
    with open(os.path.join(out, "evrard_summary.json"), "w") as fh:
        json.dump(summary, fh, indent=2)


if __name__ == "__main__":
    sys.exit(main())
