"""Stability envelope of SPH-DI: runs every extreme case and writes doc/stability.md.

    python -m sphdi extremes [--quick] [--out out/extremes] [--doc doc/stability.md]
                             [--only TEST ... [--merge]] [--reuse] [--rewrite]

(also ``python -m sphdi.extremes``).  Tests (``--only``): sedov, noh, contact,
vacuum, resolution, long, timestep, scale; ``--merge`` keeps the other tests'
records of OUT/records.json (or, without that file, of the page's table),
``--rewrite`` only rewrites the page from OUT/records.json.
The scenes are those of :mod:`sphdi.scenes.extreme`; each case is a LAMMPS input
written by :func:`sphdi.run.input_script` (plus the extra dump columns, fix
disph/h and pair keywords of :func:`case_script`) and run by the venv's ``lmp``
in its own process (:func:`run_case`), so that a LAMMPS error ends that case only
and is recorded with its message.  Each ``*_case`` function returns a record
(test, scheme, parameter, N, outcome accurate|stable|failed, reason, measured
numbers, steps, wall time); :func:`write_doc` turns the records into the page.
``--quick`` uses the reduced sizes that ``unittest/python/test_extremes.py``
asserts; the default is the full size (minutes, not run in CI).
"""
import dataclasses
import json
import os
import re
import sys

import numpy as np

from . import lammps_data, run, scenes, sph
from .exact import noh

COLUMNS = "id type x y z vx vy vz c_rho c_e"
FIX_H_STATS = "fix hstats all ave/time 1 1 1 f_h[10] f_h[11] f_h[12] file fix_h.txt format \" %.10g\""
FIX_H_NAMES = ("step", "clamped", "clamped_run", "kappa")
EXTRA_COLUMNS = "c_st[1] c_st[2] c_st[3] c_st[12] c_st[13]"   # h, n, P, neighbors, signal velocity


@dataclasses.dataclass
class Case:
    """What one LAMMPS run gave: ``ok`` (finished every output time), the first
    ERROR line (or None), the WARNING lines, snapshots (initial + each time that
    was reached), thermo columns, wall time, steps and the directory."""
    ok: bool
    error: str
    warnings: list
    snapshots: list
    thermo: dict
    wall: float
    steps: int
    workdir: str
    returncode: int
    fix_h: dict = None    # per step: clamped (now, run total) and max 1/(n dV) of fix disph/h


def case_script(scene, scheme, times, options=None, fix_h_extra="", timestep=None, dtmax=None,
                pair_extra=""):
    """The input of :func:`sphdi.run.input_script` with the h, P, neighbor and
    signal-velocity columns of compute disph/atom added to the dumps; extra
    fix disph/h keywords; ``timestep`` fixes the step (fix disph/dt is kept
    with dtmin = dtmax = timestep, so the signal velocity is still computed);
    ``dtmax`` caps the CFL step."""
    options = dataclasses.replace(options or run.Options(),
                                  extra_fix_h=((options.extra_fix_h if options else "") + " " + fix_h_extra).strip())
    text = run.input_script(scene, scheme, times, "scene.data", options)
    text = text.replace(COLUMNS, COLUMNS + " " + EXTRA_COLUMNS)
    text = text.replace("thermo_modify norm no flush yes", "thermo_modify norm no flush yes format float %.15g")
    # fix disph/h's vector every step: particles held at the h limit (now, this run) and max 1/(n dV)
    text = re.sub(r"^(fix h all disph/h .*)$", lambda m: m.group(1) + "\n" + FIX_H_STATS, text, flags=re.M)
    if pair_extra:
        text = re.sub(r"^(pair_style disph .*)$", lambda m: m.group(1) + " " + pair_extra, text, flags=re.M)
    if timestep is not None:
        text = re.sub(r"^fix dt all disph/dt (\S+)(.*)$",
                      lambda m: f"fix dt all disph/dt {m.group(1)}{m.group(2)} dtmin {timestep!r} dtmax {timestep!r}",
                      text, flags=re.M)
        text = re.sub(r"^timestep \S+$", f"timestep {timestep!r}", text, flags=re.M)
    elif dtmax is not None:
        text = re.sub(r"^fix dt all disph/dt (\S+)(.*)$",
                      lambda m: f"fix dt all disph/dt {m.group(1)}{m.group(2)} dtmax {dtmax!r}", text, flags=re.M)
    return text


def run_case(scene, scheme, times, workdir, options=None, fix_h_extra="", timestep=None,
             dtmax=None, timeout=3600, nprocs=1, pair_extra="", cache=None):
    """Run ``scene`` through the venv's ``lmp`` (a separate process, so a LAMMPS
    error ends only that run) and read back what it wrote; ``cache``: a
    :class:`sphdi.run.RunCache` of finished runs to read back instead."""
    script = case_script(scene, scheme, times, options, fix_h_extra, timestep, dtmax, pair_extra)
    return _launch(scene, script, workdir, nprocs, timeout, times, cache)


def finite(snapshot, keys=("x", "y", "z", "vx", "vy", "vz", "c_rho", "c_e")):
    """True when every listed column of the snapshot is finite."""
    return all(np.all(np.isfinite(snapshot[k])) for k in keys if k in snapshot)


# ---------------------------------------------------------------------------
# Analysis helpers
# ---------------------------------------------------------------------------


def positions(snapshot, dimension):
    return np.column_stack([snapshot[c] for c in "xyz"[:dimension]])


def radius(snapshot, dimension, center=0.0):
    return np.linalg.norm(positions(snapshot, dimension) - center, axis=1)


def kernel_density(snapshot, scene):
    """rho_i = sum_j m_j W(r_ij, h_i) (cubic spline, support 2 h_i, j = i included)
    with the h_i of the run (dump column c_st[1]): a mass density computed the
    same way for every scheme, from where the particles are."""
    from scipy.spatial import cKDTree

    dim = scene.dimension
    lo = np.array([b[0] for b in scene.box[:dim]])
    size = np.array([b[1] - b[0] for b in scene.box[:dim]])
    pos = np.mod(positions(snapshot, dim) - lo, size)
    pos[pos >= size] = 0.0
    mass = run.mass_by_type(scene)[snapshot["type"].astype(int)]
    h = snapshot["c_st[1]"]
    tree = cKDTree(pos, boxsize=size)
    sigma = sph.cubic_sigma(dim)
    rho = np.empty(len(pos))
    for i, nb in enumerate(tree.query_ball_point(pos, 2.0 * h)):
        d = pos[nb] - pos[i]
        d -= size * np.round(d / size)
        s = np.linalg.norm(d, axis=1) / h[i]
        w = sph.cubic_w(s)
        rho[i] = sigma / h[i] ** dim * np.sum(mass[nb] * w)
    return rho


def conditioning(snapshot, scene):
    """kappa_i = 1/(n_i dV_i) = rho_i/(m_i n_i): the inverse number density against
    the scheme's volume element dV_i = m_i/rho_i (1 for equal-mass SSPH; DISPH
    departs from 1 at contacts, by up to ~2 at ratio 10-100, and by decades where
    cold particles sit next to hot ones).  Returns max kappa."""
    mass = run.mass_by_type(scene)[snapshot["type"].astype(int)]
    return float(np.max(snapshot["c_rho"] / (mass * snapshot["c_st[2]"])))


def binned(r, q, edges, stat=np.mean):
    """(centres, value) of q in the bins of r (empty bins dropped)."""
    idx = np.digitize(r, edges) - 1
    centres, values = [], []
    for b in range(len(edges) - 1):
        sel = idx == b
        if sel.any():
            centres.append(0.5 * (edges[b] + edges[b + 1]))
            values.append(stat(q[sel]))
    return np.array(centres), np.array(values)


def peak_position(x, y):
    """Position of the maximum of y(x), refined by the parabola through the
    largest sample and its two neighbors (x equally spaced)."""
    k = int(np.argmax(y))
    if 0 < k < len(y) - 1:
        y0, y1, y2 = y[k - 1:k + 2]
        curvature = y0 - 2.0 * y1 + y2
        if curvature < 0:
            return float(x[k] + 0.5 * (y0 - y2) / curvature * (x[k + 1] - x[k]))
    return float(x[k])


def energy_error(thermo):
    """max |E(t) - E(0)| / E(0) of kinetic + thermal energy over the thermo output."""
    if not thermo or len(thermo.get("etotal", [])) == 0:
        return float("nan")
    e = thermo["etotal"]
    return float(np.max(np.abs(e - e[0])) / abs(e[0]))


def _fmt(value):
    if isinstance(value, str):
        return value
    if value is None or (isinstance(value, float) and not np.isfinite(value)):
        return "-"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    a = abs(value)
    if a != 0 and (a < 1e-2 or a >= 1e4):
        return f"{value:.2e}"
    return f"{value:.3g}"


def _short(message):
    """A LAMMPS ERROR/WARNING line without its prefix and source location."""
    message = re.sub(r"\s*\(src/[^)]*\)", "", message)
    return re.sub(r"^(ERROR|WARNING)( on proc \d+)?: ", "", message).strip()


def record(test, scheme, param, scene, case, outcome, why, numbers):
    return dict(test=test, scheme=scheme, param=param, N=scene.n, outcome=outcome, why=why,
                numbers=numbers, wall=case.wall if case is not None else 0.0,
                steps=case.steps if case is not None else 0,
                error=case.error if case is not None else None,
                warnings=[_short(w) for w in case.warnings] if case is not None else [])


def _failed(case):
    """(True, reason) when the run stopped or left non-finite values."""
    if case.error:
        return True, _short(case.error)
    if case.returncode != 0:
        return True, f"LAMMPS exited with code {case.returncode}"
    if not all(finite(s) for s in case.snapshots):
        return True, "non-finite values in the output"
    if len(case.snapshots) < 2:
        return True, "no output written"
    return False, ""


def scheme_label(scheme, pair_extra=""):
    return scheme + (f" {pair_extra}" if pair_extra else "")


# the schemes of the strong-shock tests: SSPH, DISPH, DISPH with the energy exponent
SHOCK_SCHEMES = (("ssph", ""), ("disph", ""), ("disph", "exponent 0.1"))
CONTACT_SCHEMES = (("ssph", ""), ("disph", ""))


# ---------------------------------------------------------------------------
# 1. Sedov-Taylor
# ---------------------------------------------------------------------------


def sedov_case(dimension, n, scheme, pair_extra, out, r_final=0.3, figures=None, cache=None):
    from .exact import sedov

    scene = scenes.sedov(n=n, dimension=dimension)
    t_end = float(sedov.shock_time(r_final, dimension=dimension, gamma=scene.gamma))
    label = scheme_label(scheme, pair_extra)
    workdir = os.path.join(out, "runs", f"sedov{dimension}d_n{n}_{label.replace(' ', '_')}")
    case = run_case(scene, scheme, [t_end], workdir, fix_h_extra="hmax 0.15", pair_extra=pair_extra, cache=cache)
    param = f"{dimension}-D, P ratio {scene.meta['pressure_ratio']:.1e}"
    bad, why = _failed(case)
    if bad:
        return record("sedov", label, param, scene, case, "failed", why, {})
    snap = case.snapshots[-1]
    t = float(case.thermo["time"][-1])
    R = float(sedov.shock_radius(t, dimension=dimension, gamma=scene.gamma))
    r = radius(snap, dimension)
    rho_k = kernel_density(snap, scene)
    edges = np.arange(0.0, 0.5, 0.5 * scene.meta["spacing"])
    rc, rho_b = binned(r, rho_k, edges)
    R_sim = peak_position(rc, rho_b)
    exact = sedov.profile(rc, t, dimension=dimension, gamma=scene.gamma)["rho"]
    inside = rc < 1.2 * R
    l1 = float(np.sum(np.abs(rho_b[inside] - exact[inside])) / np.sum(exact[inside]))
    rho2 = (scene.gamma + 1) / (scene.gamma - 1)
    internal_max = float(np.max(snap["c_rho"]) / rho2)
    err = R_sim / R - 1.0
    numbers = {"R_sim/R-1": err, "L1(rho)": l1, "peak rho/rho2": float(rho_b.max() / rho2),
               "max internal rho/rho2": internal_max, "max 1/(n dV)": conditioning(snap, scene),
               "max 1/(n dV) t=0": conditioning(case.snapshots[0], scene), "dE/E": energy_error(case.thermo)}
    if abs(err) < 0.05 and internal_max < 3.0:
        outcome, why = "accurate", ""
    else:
        why = []
        if abs(err) >= 0.05:
            why.append(f"shock {'ahead' if err > 0 else 'behind'} by {abs(err):.0%}")
        if internal_max >= 3.0:
            why.append(f"volume-element density up to {internal_max:.3g} rho2 in the cold gas")
        outcome, why = "stable", "; ".join(why)
    rec = record("sedov", label, param, scene, case, outcome, why, numbers)
    if figures is not None:
        figures.append(("sedov", dimension, label, rc, rho_b, r, rho_k, snap["c_rho"], t, scene))
    return rec


def plot_sedov(entries, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .exact import sedov

    dims = sorted({e[1] for e in entries})
    labels = []
    for e in entries:
        if e[2] not in labels:
            labels.append(e[2])
    fig, axes = plt.subplots(len(dims), len(labels), figsize=(4.0 * len(labels), 3.4 * len(dims)),
                             squeeze=False, sharey="row")
    for e in entries:
        _, dim, label, rc, rho_b, r, rho_k, rho_int, t, scene = e
        ax = axes[dims.index(dim), labels.index(label)]
        ax.plot(r, rho_int, ",", color="0.75", rasterized=True, label="scheme's own rho")
        ax.plot(r, rho_k, ",", color="0.4", rasterized=True)
        ax.plot(rc, rho_b, "b-", lw=1.2, label="kernel mass density, binned")
        grid = np.linspace(1e-3, 0.5, 600)
        ax.plot(grid, sedov.profile(grid, t, dimension=dim, gamma=scene.gamma)["rho"], "k-", lw=0.8,
                label="self-similar")
        ax.set_ylim(0, 5.0)
        ax.set_xlim(0, 0.5)
        ax.set_title(f"{dim}-D {label}, N = {scene.n}", fontsize=9)
        ax.set_xlabel("r")
    done = {(e[1], e[2]) for e in entries}
    for dim in dims:
        for label in labels:
            if (dim, label) not in done:
                ax = axes[dims.index(dim), labels.index(label)]
                ax.text(0.5, 0.5, f"{dim}-D {label}:\nthe run stopped\n(see the table)", ha="center",
                        va="center", transform=ax.transAxes, fontsize=9)
                ax.set_xticks([])
                ax.set_yticks([])
    axes[0, 0].set_ylabel("rho")
    axes[0, 0].legend(fontsize=6, loc="upper left")
    fig.suptitle("Sedov-Taylor blast, E = 1, rho = 1, P0 = 1e-6, gamma = 5/3", fontsize=10)
    fig.savefig(path, dpi=100, bbox_inches="tight")
    plt.close(fig)


# ---------------------------------------------------------------------------
# 2. Noh
# ---------------------------------------------------------------------------


def noh_case(dimension, n, scheme, pair_extra, out, t_end=0.6, figures=None, cache=None):

    scene = scenes.noh(n=n, dimension=dimension)
    label = scheme_label(scheme, pair_extra)
    workdir = os.path.join(out, "runs", f"noh{dimension}d_n{n}_{label.replace(' ', '_')}")
    case = run_case(scene, scheme, [t_end], workdir, fix_h_extra="hgrow 2", pair_extra=pair_extra, cache=cache)
    param = f"{dimension}-D, t = {t_end:g}"
    bad, why = _failed(case)
    if bad:
        return record("noh", label, param, scene, case, "failed", why, {})
    snap = case.snapshots[-1]
    t = float(case.thermo["time"][-1])
    r = radius(snap, dimension)
    rs = scene.meta["shock_speed"] * t
    rho_post = scene.meta["rho_post"]
    post = (r > 0.3 * rs) & (r < 0.8 * rs)
    rho_int = snap["c_rho"]
    dens = float(np.median(rho_int[post]) / rho_post - 1.0)
    centre = np.argsort(r)[:10]
    u = snap["c_e"] / scene.mass[0]
    wall_u = float(np.median(u[centre]) / (0.5 * scene.meta["v0"] ** 2) - 1.0)
    wall_rho = float(np.median(rho_int[centre]) / rho_post - 1.0)
    pre = (r > 1.3 * rs) & (r < 2.0 * rs)
    pre_exact = noh.profile(r[pre], t, scene.meta)["rho"]
    pre_err = float(np.median(rho_int[pre] / pre_exact) - 1.0)
    u_pre = float(np.median(u[pre]))
    numbers = {"post-shock rho/rho_post-1": dens, "centre rho err": wall_rho, "centre u err (wall heating)": wall_u,
               "pre-shock rho err": pre_err, "pre-shock u": u_pre, "max 1/(n dV)": conditioning(snap, scene),
               "dE/E": energy_error(case.thermo)}
    if abs(dens) < 0.10:
        outcome, why = "accurate", f"wall heating: u {wall_u:+.0%}, rho {wall_rho:+.0%} at the centre"
    else:
        outcome, why = "stable", f"post-shock density off by {dens:+.0%}"
    rec = record("noh", label, param, scene, case, outcome, why, numbers)
    if figures is not None:
        figures.append(("noh", dimension, label, r, rho_int, u, t, scene))
    return rec


def plot_noh(entries, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt


    fig, axes = plt.subplots(2, len(entries), figsize=(3.6 * len(entries), 5.6), squeeze=False)
    for k, (_, dim, label, r, rho, u, t, scene) in enumerate(entries):
        grid = np.linspace(1e-3, 0.6, 500)
        axes[0, k].plot(r, rho, ",", color="0.5", rasterized=True)
        axes[0, k].plot(grid, noh.profile(grid, t, scene.meta)["rho"], "k-", lw=0.8)
        axes[0, k].set_xlim(0, 0.6)
        axes[0, k].set_title(f"{dim}-D {label}, N = {scene.n}", fontsize=9)
        axes[1, k].plot(r, u, ",", color="0.5", rasterized=True)
        axes[1, k].axhline(0.5, color="k", lw=0.8)
        axes[1, k].set_xlim(0, 0.6)
        axes[1, k].set_xlabel("r")
    axes[0, 0].set_ylabel("rho")
    axes[1, 0].set_ylabel("u")
    fig.suptitle("Noh implosion, v0 = 1, gamma = 5/3 (black: exact)", fontsize=10)
    fig.savefig(path, dpi=100, bbox_inches="tight")
    plt.close(fig)


# ---------------------------------------------------------------------------
# 3. High-contrast contact
# ---------------------------------------------------------------------------


def contact_case(n, ratio, mode, scheme, out, t_end=1.0, jitter=0.1, figures=None, cache=None):
    """The blip: max |P/P0 - 1| at t = 0 on the unperturbed lattice; the dynamics
    (shape, velocities, time step) from the lattice jittered by ``jitter``
    spacings, run to ``t_end``."""
    from . import analysis

    workdir = os.path.join(out, "runs", f"square_{mode}{ratio:g}_n{n}_{scheme}")
    # SSPH with unequal masses needs a larger h at the interface than at the start
    still = scenes.square_contrast(n=n, density_ratio=ratio, mode=mode)
    probe = run_steps(still, scheme, 0, workdir + "_t0", fix_h_extra="hgrow 3", cache=cache)
    p0 = still.meta["pressure"]
    blip0 = float(np.max(np.abs(probe.snapshots[0]["c_st[3]"] / p0 - 1.0))) if probe.snapshots else float("nan")
    scene = scenes.square_contrast(n=n, density_ratio=ratio, mode=mode, jitter=jitter, seed=1)
    case = run_case(scene, scheme, [t_end], workdir, fix_h_extra="hgrow 3", cache=cache)
    param = f"ratio {ratio:g} ({'equal spacing, heavy' if mode == 'mass' else 'equal mass, dense'})"
    dt = case.thermo.get("dt", np.array([np.nan])) if case.thermo else np.array([np.nan])
    bad, why = _failed(case)
    if bad:
        return record("contact", scheme, param, scene, case, "failed", why, {"blip t=0": blip0})
    s0, s1 = case.snapshots[0], case.snapshots[-1]
    v = np.column_stack([s1["vx"], s1["vy"]])
    m = analysis.square_metrics(s0["x"], s0["y"], s1["x"], s1["y"], s0["type"] == 1, s1["c_st[3]"], v,
                                side=scene.meta["side"], p_true=p0)
    blip1 = float(np.max(np.abs(s1["c_st[3]"] / p0 - 1.0)))
    c_out = np.sqrt(scene.gamma * p0 / scene.meta.get("rho_out", 1.0))
    numbers = {"blip t=0": blip0, f"blip t={t_end:g}": blip1, "corner retention": m["corner_retention"],
               "inside fraction": m["inside_fraction"], "v_rms/c_out": m["v_rms"] / c_out,
               "max 1/(n dV)": conditioning(s1, scene),
               "dt (first)": float(dt[0]), "dt (min)": float(np.min(dt))}
    if m["corner_retention"] >= 0.5 and blip0 < 0.05:
        outcome, why = "accurate", ""
    else:
        why = []
        if blip0 >= 0.05:
            why.append(f"pressure blip {blip0:.0%} at t = 0")
        if m["corner_retention"] < 0.5:
            why.append(f"square rounds off (corner retention {m['corner_retention']:.2f})")
        outcome, why = "stable", "; ".join(why)
    rec = record("contact", scheme, param, scene, case, outcome, why, numbers)
    if figures is not None:
        figures.append(("contact", ratio, mode, scheme, s1, scene))
    return rec


def plot_contact(entries, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cols = len(entries)
    fig, axes = plt.subplots(1, cols, figsize=(2.6 * cols, 2.9), squeeze=False)
    for k, (_, ratio, mode, scheme, snap, scene) in enumerate(entries):
        ax = axes[0, k]
        inner = snap["type"] == 1
        size = 2.0 if scene.n < 3000 else 0.5
        ax.scatter(snap["x"][~inner], snap["y"][~inner], s=size, c="0.6", lw=0)
        ax.scatter(snap["x"][inner], snap["y"][inner], s=size, c="tab:red", lw=0)
        ax.set_aspect("equal")
        ax.set_xlim(0, 1)
        ax.set_ylim(0, 1)
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_title(f"{scheme} {mode} {ratio:g}", fontsize=8)
    fig.suptitle("Hydrostatic square at high density ratio, final positions (red: dense)", fontsize=9)
    fig.savefig(path, dpi=100, bbox_inches="tight")
    plt.close(fig)


# ---------------------------------------------------------------------------
# 4. Vacuum / free surface
# ---------------------------------------------------------------------------


def blob_case(dimension, n, scheme, out, t_end=0.1, fix_h_extra="hmax 0.3", tag="hmax 0.3",
              figures=None, length=3.0, cache=None):
    """Ball of gas expanding into vacuum in the periodic box of side ``length``
    (it must hold the vacuum front bound R0 + 2 c0 t/(gamma-1) and a support);
    with ``overflow clamp`` the particles held at the h limit are counted."""

    scene = scenes.blob(n=n, dimension=dimension, length=length)
    workdir = os.path.join(out, "runs", f"blob{dimension}d_n{n}_{scheme}_{tag.replace(' ', '_').replace(',', '')}")
    case = run_case(scene, scheme, [t_end], workdir, fix_h_extra=fix_h_extra, cache=cache)
    param = f"{dimension}-D, fix disph/h {tag}"
    bad, why = _failed(case)
    if bad:
        return record("vacuum", scheme, param, scene, case, "failed", why, {})
    s0, s1 = case.snapshots[0], case.snapshots[-1]
    t = float(case.thermo["time"][-1])
    r = radius(s1, dimension)
    front = scene.meta["radius"] + scene.meta["front_speed"] * t
    # the outer layer of the initial state (the kernel sums miss neighbors there)
    r0 = radius(s0, dimension)
    edge0 = r0 > scene.meta["radius"] - 1.0 / n
    p = s1["c_st[3]"]
    rho_k1 = kernel_density(s1, scene)
    ratio1 = s1["c_rho"] / rho_k1
    numbers = {"r_out/bound": float(r.max() / front), "dE/E": energy_error(case.thermo),
               "edge rho/rho_true t=0": float(np.median(s0["c_rho"][edge0]) / scene.meta["rho"]),
               "edge P/P0 t=0": float(np.median(s0["c_st[3]"][edge0]) / scene.meta["pressure"]),
               "min P/P0": float(p.min() / scene.meta["pressure"]),
               "max rho/rho_kernel": float(ratio1.max()), "min rho/rho_kernel": float(ratio1.min()),
               "max 1/(n dV)": conditioning(s1, scene),
               "h_max/h0": float(s1["c_st[1]"].max() / np.median(s0["c_st[1]"])),
               "median neighbors": float(np.median(s1["c_st[12]"]))}
    clamped_end = 0
    if case.fix_h is not None:
        clamped_end = int(case.fix_h["clamped"][-1])
        numbers.update({"clamped (max)": int(case.fix_h["clamped"].max()), "clamped (end)": clamped_end,
                        "max 1/(n dV) (run)": float(case.fix_h["kappa"].max())})
    # a gas whose particles have lost most of their neighbors is no longer resolved
    nngb = sph.default_nngb(scene.dimension)
    resolved = numbers["median neighbors"] >= 0.5 * nngb
    ok = numbers["r_out/bound"] <= 1.0 and numbers["dE/E"] < 1e-2 and resolved
    outcome = "accurate" if ok else "stable"
    why = []
    if numbers["r_out/bound"] > 1.0:
        why.append("front faster than 2c/(gamma-1)")
    if numbers["dE/E"] >= 1e-2:
        why.append("energy error")
    if not resolved:
        why.append(f"unresolved: median {numbers['median neighbors']:g} neighbors (NNGB {nngb:g})")
    if clamped_end:
        why.append(f"{clamped_end} of {scene.n} particles held at the h limit at the end")
    why = "; ".join(why)
    rec = record("vacuum", scheme, param, scene, case, outcome, why, numbers)
    if figures is not None:
        figures.append(("blob", dimension, scheme, s1, scene, t))
    return rec


# ---------------------------------------------------------------------------
# 5. Resolution extremes
# ---------------------------------------------------------------------------


def nearest_neighbor_distance(snapshot, scene):
    from scipy.spatial import cKDTree

    dim = scene.dimension
    lo = np.array([b[0] for b in scene.box[:dim]])
    size = np.array([b[1] - b[0] for b in scene.box[:dim]])
    pos = np.mod(positions(snapshot, dim) - lo, size)
    pos[pos >= size] = 0.0
    d, _ = cKDTree(pos, boxsize=size).query(pos, k=2)
    return d[:, 1]


def nngb_case(n, nngb, kernel, gradient, out, t_end=4.0, figures=None, cache=None):
    """Uniform gas at rest (P = rho = 1) on an fcc lattice jittered by 0.15
    spacings, viscosity with the Balsara switch, run to ``t_end`` (~5 sound
    crossings of the unit box at t = 4); pairing = particles whose nearest
    neighbor is closer than half the mean spacing."""

    scene = scenes.uniform(n=n, dimension=3, lattice_kind="hex", jitter=0.15, seed=3)
    spacing = (1.0 / scene.n) ** (1.0 / 3.0)
    options = run.Options(nngb=nngb, kernel=kernel, switch="balsara")
    label = kernel + (" exact" if gradient == "exact" else "")
    workdir = os.path.join(out, "runs", f"nngb{nngb}_{label.replace(' ', '_')}_n{n}")
    case = run_case(scene, "disph", [t_end], workdir, options=options,
                    pair_extra=f"gradient {gradient}" if gradient else "", cache=cache)
    param = f"3-D NNGB {nngb}, {label}"
    bad, why = _failed(case)
    if bad:
        return record("resolution", "disph", param, scene, case, "failed", why, {})
    s0, s1 = case.snapshots[0], case.snapshots[-1]
    d0 = nearest_neighbor_distance(s0, scene) / spacing
    d1 = nearest_neighbor_distance(s1, scene) / spacing
    c0 = np.sqrt(scene.gamma * 1.0)
    v = np.sqrt(s1["vx"] ** 2 + s1["vy"] ** 2 + s1["vz"] ** 2)
    paired = float(np.mean(d1 < 0.5))
    numbers = {"paired (d_nn<0.5a)": paired, "paired t=0": float(np.mean(d0 < 0.5)),
               "median d_nn/a": float(np.median(d1)), "v_rms/c": float(np.sqrt(np.mean(v**2)) / c0),
               "dE/E": energy_error(case.thermo), "dt": float(case.thermo["dt"][-1])}
    if paired > 0.05:
        outcome, why = "stable", f"pairing: {paired:.0%} of particles within 0.5 spacing of a neighbor"
    else:
        outcome, why = "accurate", ""
    rec = record("resolution", "disph", param, scene, case, outcome, why, numbers)
    if figures is not None:
        figures.append(("nngb", nngb, label, d1))
    return rec


def plot_nngb(entries, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    labels = []
    for e in entries:
        if e[2] not in labels:
            labels.append(e[2])
    fig, axes = plt.subplots(1, len(labels), figsize=(4.2 * len(labels), 3.3), squeeze=False, sharey=True)
    bins = np.linspace(0.0, 1.4, 57)
    for _, nngb, label, d in entries:
        ax = axes[0, labels.index(label)]
        ax.hist(d, bins=bins, histtype="step", label=f"NNGB {nngb}", density=True)
        ax.set_title(label, fontsize=9)
        ax.set_xlabel("nearest-neighbor distance / mean spacing")
    axes[0, 0].legend(fontsize=7)
    fig.suptitle("Pair-separation histogram after the run (3-D, jittered fcc start)", fontsize=10)
    fig.savefig(path, dpi=100, bbox_inches="tight")
    plt.close(fig)


def graded_case(per_ring, scheme, out, t_end=0.3, figures=None, cache=None):

    scene = scenes.graded_disc(per_ring=per_ring)
    workdir = os.path.join(out, "runs", f"graded{per_ring}_{scheme}")
    case = run_case(scene, scheme, [t_end], workdir, fix_h_extra="hgrow 4", cache=cache)
    param = f"2-D, h over {scene.meta['h_ratio']:.0f}x"
    bad, why = _failed(case)
    if bad:
        return record("resolution", scheme, param, scene, case, "failed", why, {})
    s1 = case.snapshots[-1]
    ring = scene.meta["ring"]
    rings = scene.meta["rings"]
    # rings that no edge rarefaction has reached: log-distance > c t / r from both edges
    lnq = np.log(scene.meta["q"])
    reach = 1.5 * np.sqrt(scene.gamma * scene.meta["pressure"]) * t_end / lnq   # rings
    middle = (ring > reach) & (ring < rings - 1 - reach)
    r0 = scene.meta["radius"]
    c_local = np.sqrt(scene.gamma * (scene.gamma - 1.0) * scene.u)
    v = np.sqrt(s1["vx"] ** 2 + s1["vy"] ** 2)
    h = s1["c_st[1]"]
    numbers = {"h_max/h_min": float(h.max() / h.min()), "middle rings": int(middle.sum() / scene.meta["per_ring"]),
               "v/c rms (middle)": float(np.sqrt(np.mean((v[middle] / c_local[middle]) ** 2))),
               "|P-P0|/P0 median (middle)": float(np.median(np.abs(s1["c_st[3]"][middle] / scene.meta["pressure"] - 1))),
               "dE/E": energy_error(case.thermo), "steps": case.steps}
    ok = numbers["v/c rms (middle)"] < 0.05 and numbers["|P-P0|/P0 median (middle)"] < 0.05
    rec = record("resolution", scheme, param, scene, case, "accurate" if ok else "stable",
                 "" if ok else "equilibrium not kept", numbers)
    if figures is not None:
        figures.append(("graded", scheme, r0, v / c_local, h, s1["c_st[3]"], middle, scene))
    return rec


# ---------------------------------------------------------------------------
# 6. Long runs and the time step
# ---------------------------------------------------------------------------


def _settled(dimension, n):
    """Uniform gas on a glass when the glass builder is available, else jittered hex."""

    try:
        return scenes.uniform(n=n, dimension=dimension, lattice_kind="glass"), "glass"
    except (ValueError, AttributeError):
        return scenes.uniform(n=n, dimension=dimension, lattice_kind="hex", jitter=0.05), "jittered lattice"


def steps_script(scene, scheme, steps, options=None, pair_extra="", timestep=None, thermo_every=100,
                 fix_h_extra=""):
    """An input that runs a fixed number of steps (dumps before and after)."""
    options = dataclasses.replace(options or run.Options(), thermo_every=thermo_every)
    text = case_script(scene, scheme, [], options, fix_h_extra=fix_h_extra, timestep=timestep,
                       pair_extra=pair_extra)
    cols = COLUMNS + " " + EXTRA_COLUMNS
    return text + f"run {int(steps)}\nwrite_dump all custom dump.1 {cols} modify format float %.10g\n"


def run_steps(scene, scheme, steps, workdir, options=None, pair_extra="", timestep=None, timeout=3600,
              thermo_every=100, fix_h_extra="", cache=None):
    """Run ``steps`` steps (dump.0 before, dump.1 after); like :func:`run_case`."""
    script = steps_script(scene, scheme, steps, options, pair_extra, timestep, thermo_every, fix_h_extra)
    return _launch(scene, script, workdir, 1, timeout, None, cache)


def _launch(scene, script, workdir, nprocs, timeout, times, cache):
    """Run ``script`` on ``scene`` in ``workdir`` (:func:`sphdi.run.run_script`);
    collect what it wrote: the snapshots at t = 0 and at ``times``, or (``times``
    None) dump.0 and dump.1."""
    os.makedirs(workdir, exist_ok=True)
    lammps_data.write_data(os.path.join(workdir, "scene.data"), scene)
    process = run.run_script(script, workdir, cache=cache, stale=("fix_h.txt",), nprocs=nprocs,
                             timeout=timeout, progress=False)
    log_path = os.path.join(workdir, "log.lammps")
    log = open(log_path).read() if os.path.exists(log_path) else ""
    lines = (log + "\n" + (process.error or "") + "\n" + process.output).splitlines()
    errors = [line.strip() for line in lines if line.lstrip().startswith("ERROR")]
    warnings = sorted({line.strip() for line in log.splitlines() if line.lstrip().startswith("WARNING")})
    snapshots = [lammps_data.read_dump(os.path.join(workdir, name))[0]
                 for name in ("dump.0", "dump.1") if os.path.exists(os.path.join(workdir, name))]
    if times is not None:  # a run that stopped early has the snapshots it wrote
        snapshots = snapshots[:1] + run.snapshots_at(workdir, times, strict=False)
    n_outputs = 1 if times is None else len(times)
    thermo = run.parse_thermo(log)
    steps = int(thermo["step"][-1]) if thermo else 0
    rc = process.returncode
    ok = rc == 0 and not errors and len(snapshots) == n_outputs + 1
    return Case(ok, errors[0] if errors else None, warnings, snapshots, thermo, process.wall, steps, workdir, rc,
                _read_fix_h(os.path.join(workdir, "fix_h.txt")))


def _read_fix_h(path):
    """The columns of FIX_H_STATS (None when the run wrote none)."""
    if not os.path.exists(path):
        return None
    with open(path) as fh:
        lines = [line for line in fh if line.strip() and not line.startswith("#")]
    if not lines:    # stopped at setup, before the first output
        return None
    rows = np.loadtxt(lines, ndmin=2)
    return {name: rows[:, k] for k, name in enumerate(FIX_H_NAMES)}


def longrun_case(dimension, n, steps, scheme, out, cache=None):
    scene, kind = _settled(dimension, n)
    workdir = os.path.join(out, "runs", f"longrun{dimension}d_n{n}_{scheme}")
    case = run_steps(scene, scheme, steps, workdir, thermo_every=max(1, steps // 100), cache=cache)
    param = f"{dimension}-D {kind}, {steps} steps"
    bad, why = _failed(case)
    if bad:
        return record("long run", scheme, param, scene, case, "failed", why, {})
    s1 = case.snapshots[-1]
    c0 = float(np.sqrt(scene.gamma * (scene.gamma - 1.0) * scene.u[0]))
    v = np.sqrt(sum(s1[f"v{c}"] ** 2 for c in "xyz"[:dimension]))
    e = case.thermo["etotal"]
    numbers = {"dE/E": energy_error(case.thermo), "drift (end)": float((e[-1] - e[0]) / e[0]),
               "v_rms/c": float(np.sqrt(np.mean(v**2)) / c0), "v_max/c": float(v.max() / c0),
               "rho scatter": float(np.std(s1["c_rho"]) / np.mean(s1["c_rho"])),
               "t_end (sound crossings)": float(case.thermo["time"][-1] * c0)}
    ok = numbers["dE/E"] < 1e-3 and numbers["v_rms/c"] < 0.05
    return record("long run", scheme, param, scene, case, "accurate" if ok else "stable",
                  "" if ok else "drift or spurious velocities", numbers)


def scale_case(exponent10, scheme, out, n=32, steps=50, cache=None):
    """Uniform 2-D gas (jittered hex lattice, rho = 1) with u = 10^exponent10 (so P
    and every speed scale, the dynamics are scale-free): the run must look the
    same as at u = 1 in units of the sound speed."""

    scene = scenes.uniform(n=n, dimension=2, pressure=1.0, lattice_kind="hex", jitter=0.1, seed=5)
    scene.u = scene.u * 10.0 ** exponent10
    workdir = os.path.join(out, "runs", f"scale{exponent10:+d}_{scheme}")
    case = run_steps(scene, scheme, steps, workdir, cache=cache)
    param = f"u x 1e{exponent10:+d} (2-D, {steps} steps)"
    bad, why = _failed(case)
    if bad:
        return record("energy scale", scheme, param, scene, case, "failed", why, {})
    s1 = case.snapshots[-1]
    c0 = float(np.sqrt(scene.gamma * (scene.gamma - 1.0) * scene.u[0]))
    v = np.sqrt(s1["vx"] ** 2 + s1["vy"] ** 2)
    numbers = {"v_rms/c": float(np.sqrt(np.mean(v**2)) / c0), "dE/E": energy_error(case.thermo),
               "dt c0": float(case.thermo["dt"][-1] * c0)}
    return record("energy scale", scheme, param, scene, case, "accurate", "", numbers)


def timestep_case(factor, scheme, out, n_left=64, t_end=0.1, cache=None):
    """2-D Sod tube with a fixed time step = factor x the CFL step of the initial state."""
    from . import analysis

    scene = scenes.sod(n_left=n_left, dimension=2, lattice_kind="hex", cross_section_cells=6)
    probe = run_steps(scene, scheme, 0, os.path.join(out, "runs", f"dtprobe_{scheme}"), cache=cache)
    dt_cfl = float(probe.thermo["dt"][0])
    dt = factor * dt_cfl
    workdir = os.path.join(out, "runs", f"timestep{factor:g}_{scheme}")
    if factor < 0.01:      # tiny steps: a fixed number of them
        case = run_steps(scene, scheme, 1000, workdir, timestep=dt, cache=cache)
        param = f"dt = {factor:g} x CFL, 1000 steps"
    else:
        case = run_case(scene, scheme, [t_end], workdir, timestep=dt, cache=cache)
        param = f"dt = {factor:g} x CFL, to t = {t_end:g}"
    bad, why = _failed(case)
    if bad:
        return record("time step", scheme, param, scene, case, "failed", why, {"dt_CFL": dt_cfl})
    s1 = case.snapshots[-1]
    t = float(case.thermo["time"][-1])
    numbers = {"dt_CFL": dt_cfl, "dE/E": energy_error(case.thermo)}
    if factor >= 0.01:
        sol = analysis.sod_tube_exact(s1["x"], t, scene.meta)
        numbers["L1(rho)"] = float(np.mean(np.abs(s1["c_rho"] - sol["rho"])))
    ok = numbers["dE/E"] < 1e-3 and numbers.get("L1(rho)", 0.0) < 0.05
    return record("time step", scheme, param, scene, case, "accurate" if ok else "stable",
                  "" if ok else "energy error or wrong profile", numbers)


def plot_graded(entries, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(12, 3.3))
    for _, scheme, r, v_over_c, h, p, middle, scene in entries:
        axes[0].loglog(r, h, ",", rasterized=True, label=scheme)
        axes[1].semilogx(r, v_over_c, ",", rasterized=True, label=scheme)
        axes[2].semilogx(r, p, ",", rasterized=True, label=scheme)
    axes[0].set_ylabel("h")
    axes[1].set_ylabel("|v| / c(r)")
    axes[2].set_ylabel("P")
    for ax in axes:
        ax.set_xlabel("r")
    axes[0].legend(fontsize=7, markerscale=20)
    fig.suptitle("Graded disc at uniform pressure (spacing ~ r, 3 decades of h), end of run", fontsize=10)
    fig.savefig(path, dpi=100, bbox_inches="tight")
    plt.close(fig)


def plot_blob(entries, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(entries), figsize=(3.6 * len(entries), 3.2), squeeze=False)
    for k, (_, dim, scheme, snap, scene, t) in enumerate(entries):
        r = radius(snap, dim)
        ax = axes[0, k]
        ax.semilogy(r, snap["c_st[3]"], ",", rasterized=True, label="P")
        ax.semilogy(r, snap["c_rho"], ",", rasterized=True, label="rho")
        ax.axvline(scene.meta["radius"] + scene.meta["front_speed"] * t, color="k", lw=0.8)
        ax.set_title(f"{dim}-D {scheme}, t = {t:g}", fontsize=9)
        ax.set_xlabel("r")
    axes[0, 0].legend(fontsize=7, markerscale=20)
    fig.suptitle("Gas ball expanding into vacuum (line: vacuum front bound R0 + 2 c0 t/(gamma-1))", fontsize=10)
    fig.savefig(path, dpi=100, bbox_inches="tight")
    plt.close(fig)


# ---------------------------------------------------------------------------
# Driver
# ---------------------------------------------------------------------------

SIZES = {
    "quick": dict(sedov={2: 64, 3: 32}, noh={2: 48, 3: 14}, contact_n=32,
                  contact_spacing=((10, 32), (100, 16)), contact_t=0.5, blob={2: 64, 3: 32},
                  nngb_n=12, nngb=(16, 64, 200), graded=64, longrun=(2, 32, 1000),
                  dt_factors=(0.001, 1, 2, 3, 5), dt_n=64),
    "full": dict(sedov={2: 128, 3: 40}, noh={2: 112, 3: 20}, contact_n=64,
                 contact_spacing=((10, 48), (100, 24)), contact_t=1.0, blob={2: 128, 3: 48},
                 nngb_n=16, nngb=(16, 32, 64, 128, 200), graded=128, longrun=(3, 16, 10000),
                 dt_factors=(0.001, 1, 2, 3, 5), dt_n=128),
}
KERNELS = (("cubic", ""), ("cubic", "exact"), ("wendland2", ""))
BLOB_LONG_BOX = 10.0    # box side of the vacuum runs to t = 1: holds the front bound (4.1) and a support
TESTS = ("sedov", "noh", "contact", "vacuum", "resolution", "long", "timestep", "scale")


def run_all(size="quick", out="out/extremes", only=None, log=print, cache=None):
    """Every case of the envelope at the given size; returns (records, figure paths).
    ``cache``: a :class:`sphdi.run.RunCache` of finished runs to read back."""
    cfg = SIZES[size]
    only = set(only or TESTS)
    os.makedirs(out, exist_ok=True)
    records, figs = [], {}

    def add(rec):
        records.append(rec)
        log(f"  {rec['test']:<10} {rec['scheme']:<20} {rec['param']:<40} N={rec['N']:<7} "
            f"{rec['outcome']:<9} {rec['wall']:6.1f} s  {rec['why']}")

    if "sedov" in only:
        entries = []
        for dim in (2, 3):
            for scheme, extra in SHOCK_SCHEMES:
                add(sedov_case(dim, cfg["sedov"][dim], scheme, extra, out, figures=entries, cache=cache))
        if entries:
            plot_sedov(entries, os.path.join(out, "sedov.png"))
            figs["Sedov-Taylor density profiles"] = "sedov.png"
    if "noh" in only:
        entries = []
        for dim in (2, 3):
            for scheme, extra in SHOCK_SCHEMES:
                add(noh_case(dim, cfg["noh"][dim], scheme, extra, out, figures=entries, cache=cache))
        if entries:
            plot_noh(entries, os.path.join(out, "noh.png"))
            figs["Noh implosion profiles"] = "noh.png"
    if "contact" in only:
        entries = []
        for ratio in (10, 100, 1000):
            for scheme, _ in CONTACT_SCHEMES:
                add(contact_case(cfg["contact_n"], ratio, "mass", scheme, out, t_end=cfg["contact_t"],
                                 figures=entries, cache=cache))
        for ratio, n in cfg["contact_spacing"]:
            for scheme, _ in CONTACT_SCHEMES:
                add(contact_case(n, ratio, "spacing", scheme, out, t_end=cfg["contact_t"], figures=entries, cache=cache))
        if entries:
            plot_contact(entries, os.path.join(out, "contact.png"))
            figs["High-contrast square, final positions"] = "contact.png"
    if "vacuum" in only:
        entries = []
        for scheme, _ in CONTACT_SCHEMES:
            add(blob_case(2, cfg["blob"][2], scheme, out, t_end=0.1, fix_h_extra="", tag="defaults", cache=cache))
        for dim in (2, 3):
            for scheme, _ in CONTACT_SCHEMES:
                add(blob_case(dim, cfg["blob"][dim], scheme, out, t_end=0.3, fix_h_extra="hmax 0.3",
                              tag="hmax 0.3", figures=entries, cache=cache))
            for scheme, _ in CONTACT_SCHEMES[1:]:
                add(blob_case(dim, cfg["blob"][dim], scheme, out, t_end=1.0, fix_h_extra="hmax 0.3",
                              tag="hmax 0.3, to t = 1", length=BLOB_LONG_BOX, cache=cache))
        # with overflow clamp to t = 1
        for dim in (2, 3):
            for extra, tag in (("overflow clamp", "overflow clamp"),
                               ("hmax 0.3 overflow clamp", "hmax 0.3 overflow clamp")):
                for scheme, _ in CONTACT_SCHEMES:
                    add(blob_case(dim, cfg["blob"][dim], scheme, out, t_end=1.0, fix_h_extra=extra,
                                  tag=f"{tag}, to t = 1", length=BLOB_LONG_BOX,
                                  figures=entries if "hmax" in extra else None, cache=cache))
        if entries:
            plot_blob(entries, os.path.join(out, "blob.png"))
            figs["Expansion into vacuum"] = "blob.png"
    if "resolution" in only:
        entries = []
        for kernel, gradient in KERNELS:
            for nngb in cfg["nngb"]:
                add(nngb_case(cfg["nngb_n"], nngb, kernel, gradient, out, figures=entries, cache=cache))
        if entries:
            plot_nngb(entries, os.path.join(out, "pairing.png"))
            figs["Pair-separation histograms"] = "pairing.png"
        entries = []
        for scheme, _ in CONTACT_SCHEMES:
            add(graded_case(cfg["graded"], scheme, out, figures=entries, cache=cache))
        if entries:
            plot_graded(entries, os.path.join(out, "graded.png"))
            figs["Three decades of h in one run"] = "graded.png"
    if "long" in only:
        dim, n, steps = cfg["longrun"]
        for scheme, _ in CONTACT_SCHEMES:
            add(longrun_case(dim, n, steps, scheme, out, cache=cache))
    if "timestep" in only:
        for factor in cfg["dt_factors"]:
            for scheme, _ in CONTACT_SCHEMES:
                add(timestep_case(factor, scheme, out, n_left=cfg["dt_n"], cache=cache))
    if "scale" in only:
        for exponent10 in (0, -100, -150, -200, 150, 200):
            for scheme, _ in CONTACT_SCHEMES:
                add(scale_case(exponent10, scheme, out, cache=cache))
    return records, figs


# ---------------------------------------------------------------------------
# The table of doc/stability.md
# ---------------------------------------------------------------------------

def _outcome_cell(rec):
    if rec["outcome"] == "failed":
        cell = f"**failed**: {rec['why']}"
    elif rec["outcome"] == "stable":
        cell = f"stable, inaccurate: {rec['why']}"
    else:
        cell = "**accurate**" + (f" ({rec['why']})" if rec["why"] else "")
    for w in rec.get("warnings", [])[:2]:
        cell += f"; WARNING: {w}"
    return cell


def summary(records):
    """One row per test and parameter, one column per scheme: the outcome."""
    schemes = list(dict.fromkeys(r["scheme"] for r in records))
    rows, cells = [], {}
    for r in records:
        key = (r["test"], r["param"])
        if key not in cells:
            rows.append(key)
            cells[key] = {}
        word = {"accurate": "accurate", "stable": "stable, inaccurate", "failed": "**failed**"}[r["outcome"]]
        cells[key][r["scheme"]] = word
    out = ["| test | parameter | " + " | ".join(schemes) + " |", "|---|---|" + "---|" * len(schemes)]
    for key in rows:
        out.append(f"| {key[0]} | {key[1]} | " + " | ".join(cells[key].get(s, "") for s in schemes) + " |")
    return "\n".join(out)


def table(records):
    rows = ["| test | scheme | parameter | N | outcome | measured | steps | wall (s) |",
            "|---|---|---|---:|---|---|---:|---:|"]
    for r in records:
        numbers = "; ".join(f"{k} {_fmt(v)}" for k, v in r["numbers"].items())
        rows.append(f"| {r['test']} | {r['scheme']} | {r['param']} | {r['N']} | {_outcome_cell(r)} | "
                    f"{numbers} | {r['steps']} | {r['wall']:.1f} |".replace(" | 0.0 |", " | - |"))
    return "\n".join(rows)


REMEDIES = [
    (r"need a smoothing length above the limit",
     "a particle needs h above the cap of fix disph/h (free surface at the start, expansion into "
     "vacuum, evacuated blast centre): give the `hgrow` or `hmax` the message names; for an expansion "
     "into vacuum use `overflow clamp` with an `hmax` (the outermost particles keep h = hmax and the "
     "neighbors they have), or continue in several shorter runs (each run re-derives the cap)"),
    (r"unresolved: median",
     "`overflow clamp` with a cap far below what the expansion needs (the default `hgrow`, 1.25 x the "
     "largest h per run): every particle ends held at the cap without neighbors, a ballistic cloud "
     "(finite, energy conserved, no longer a fluid); give the `hmax` the expanded gas needs"),
    (r"internal energy esph = -",
     "u < 0 after a step: the energy equation overshot (time step above the CFL limit, or the DISPH "
     "grad-h term at a strong shock); lower the CFL factor, or use `pair_style disph disph exponent 0.1` "
     "for strong shocks"),
    (r"volume-element density",
     "DISPH (exponent 1) at a pressure jump of many decades: the smoothed pressure of a cold particle "
     "is dominated by hot neighbors, so its volume element collapses; use `exponent 0.1`"),
    (r"pressure blip",
     "SSPH at a contact (or DISPH where h jumps by a large factor across the contact): the "
     "density-weighted volume element is wrong on both sides"),
    (r"non-finite force or energy rate",
     "a force or energy rate overflowed (extreme values of u, v, masses or viscosity): the pair "
     "stops with the atom and the step; rescale the units or the offending input"),
    (r"pairing",
     "pairing instability of the cubic spline with the exact gradient at large NNGB: use the default "
     "`gradient tc92` or a Wendland kernel"),
]


def records_from_page(path):
    """The records and figures of a page written by :func:`write_doc`, read back
    from its "Measured numbers" table (numbers as the page prints them), for
    ``--merge`` without OUT/records.json."""
    with open(path) as fh:
        text = fh.read()
    section = text.split("## Measured numbers", 1)[1].split("\n## ", 1)[0]
    records = []
    for line in section.splitlines()[3:]:
        if not line.startswith("| "):
            continue
        test, scheme, param, n, cell, numbers, steps, wall = line[2:-2].split(" | ")
        cell, *warnings = cell.split("; WARNING: ")
        for word, outcome in (("**accurate**", "accurate"), ("stable, inaccurate", "stable"), ("**failed**", "failed")):
            if cell.startswith(word):
                why = cell[len(word):].lstrip(": ")
                if outcome == "accurate" and why:
                    why = why[1:-1]    # "(...)"
                break
        else:
            raise ValueError(f"{path}: no outcome in {cell!r}")
        values = dict(item.rsplit(" ", 1) for item in numbers.split("; ") if item)
        records.append(dict(test=test, scheme=scheme, param=param, N=int(n), outcome=outcome, why=why,
                            numbers=values, wall=0.0 if wall == "-" else float(wall), steps=int(steps),
                            error=f"ERROR: {why}" if outcome == "failed" else None, warnings=warnings))
    figures = dict(re.findall(r"^- (.+): `[^`]*/([^/`]+)`$", text.split("## Figures", 1)[-1], flags=re.M))
    return {"records": records, "figures": figures}


def findings(records):
    out = []
    for pattern, text in REMEDIES:
        hits = [r for r in records if re.search(pattern, r["why"] or "")]
        if hits:
            where = ", ".join(sorted({f"{r['test']} {r['scheme']} ({r['param']})" for r in hits}))
            out.append(f"- {text}. Seen in: {where}.")
    return "\n".join(out) if out else "- none"


def clamp_summary(records):
    """The sentence of the advice on the vacuum runs with hmax and overflow clamp."""
    runs = [r for r in records if r["test"] == "vacuum" and "hmax" in r["param"] and "clamp" in r["param"]]
    if not runs:
        return "the outermost particles keep h = hmax (not measured at this size)."
    ok = [r for r in runs if r["outcome"] == "accurate"]
    if not ok:
        return "the runs to t = 1 did not stay accurate (see the table)."
    value = lambda r, key: float(r["numbers"][key])
    span = lambda key: f"{_fmt(min(value(r, key) for r in ok))}-{_fmt(max(value(r, key) for r in ok))}"
    held = [value(r, "clamped (end)") / r["N"] for r in ok]
    return (f"{len(ok)} of {len(runs)} runs to t = 1 (2-D and 3-D, both schemes) stay accurate, with an "
            f"energy error of {span('dE/E')}, r_out/bound {span('r_out/bound')}, h up to "
            f"{span('h_max/h0')} h0, and {min(held):.0%}-{max(held):.0%} of the particles (the outermost) "
            f"held at hmax at the end while the median particle keeps {span('median neighbors')} "
            "neighbors.")


def write_doc(records, figs, path, size, out):
    cfg = SIZES[size]
    rel = os.path.relpath(out, os.path.dirname(os.path.abspath(path)) or ".")
    lines = [DOC_HEAD.format(size=size, command="python -m sphdi extremes" + (" --quick" if size == "quick" else "")),
             "", "## The envelope", "", summary(records), "",
             "## Measured numbers", "", table(records), "",
             "## What failed, and what to do", "", findings(records), "",
             DOC_ADVICE.format(clamp_summary=clamp_summary(records)), "",
             DOC_NOTES.format(**{k: v for k, v in cfg.items() if not isinstance(v, dict)},
                              sedov2=cfg["sedov"][2], sedov3=cfg["sedov"][3], noh2=cfg["noh"][2],
                              noh3=cfg["noh"][3], blob2=cfg["blob"][2], blob3=cfg["blob"][3],
                              blob_box=BLOB_LONG_BOX), ""]
    if figs:
        lines += ["## Figures", "", f"Written to `{out}/` (not in the repository):", ""]
        lines += [f"- {name}: `{rel}/{file}`" for name, file in figs.items()]
        lines.append("")
    with open(path, "w") as fh:
        fh.write("\n".join(lines))


DOC_HEAD = """# Stability envelope of SPH-DI

Where each scheme stays stable and accurate at the extremes (strong shocks, huge
density contrasts, vacuum, resolution and time-step extremes, long runs), and how
the code fails where it does.  This page is written by `{command}`
(size *{size}*; the full size is not run in CI, `make test` asserts the reduced
size in `unittest/python/test_extremes.py`; `--only TEST ... --merge` reruns
some tests and keeps the other rows).  Every run is a LAMMPS input script
(`in.run`) kept under `out/extremes/runs/`.

Schemes: `ssph` = `pair_style disph ssph`, `disph` = `pair_style disph disph`,
`disph exponent 0.1` = DISPH with the energy exponent k = 0.1 (see
[pair_disph.rst](pair_disph.rst)).  Unless a row says otherwise: cubic spline
with the TC92 gradient, viscosity alpha = 1, beta = 3, no switch, NNGB 50 (3-D) /
20 (2-D), `fix disph/dt 0.3`, gamma = 5/3, one MPI rank.

Outcomes: **accurate** = the measured error is inside the tolerance of the test
(given below); *stable, inaccurate* = the run finished with finite values but
outside the tolerance (the reason is given); **failed** = LAMMPS stopped with the
quoted error (no run ended in a crash, a hang or a NaN)."""

DOC_ADVICE = """## Protections and advice

What the code does at the extremes (all of it visible in the table):

- Every step, fix disph/h stops the run with the atom ID and the step when a
  particle has a non-finite velocity, esph <= 0 or non-finite, a mass <= 0, or
  non-finite SPH sums (positions also on reneighboring steps, before LAMMPS'
  own check, which names no atom); pair disph stops with the atom ID and the
  step on a non-finite force or energy rate.  No case above propagated a NaN:
  every failure is one of these messages or a message about h.
- Smoothing lengths: a particle that needs h above the cap stops the run with
  the count, the h needed (in units of the largest h at the start of the run)
  and the `hgrow` and `hmax` that would hold it (`overflow error`, the default);
  with `overflow clamp` it keeps h = the cap and the neighbors it has, with the
  grad-h factor of a fixed h (A_i = 0: the forces stay the gradient of the
  thermal energy, momentum and energy are conserved to round-off), counted every
  step (fix disph/h vector elements 10 and 11) and warned once per run with the
  count.  Solves that miss the tolerance are counted, warned once, and stop the
  run beyond the fraction *maxfail*; an hmax whose neighbor cutoff exceeds twice
  the periodic box length is refused at the start.
- Conditioning: fix disph/h computes kappa = 1/(n dV) every step (vector element
  12; the "max 1/(n dV)" columns) and, for DISPH, warns once per run with the
  count of particles above `kappamax` (default 100), naming `exponent 0.1`.  The
  Sedov start has kappa up to ~5e7 in DISPH (2.5 with exponent 0.1); every other
  case above stays below 14 (Noh), contacts and vacuum below 2.
- Time step: fix disph/h warns once per run (keyword *cflcheck*, default 1) when
  dt exceeds the Courant limit min 2h/v_sig, and counts the steps that do (the
  time-step rows above show the warning).

Advice, from the measurements:

- Strong shocks (pressure ratios above ~1e3, blast waves, accretion shocks): use
  `pair_style disph disph exponent 0.1` (or SSPH).  Plain DISPH gives the cold
  particles in front of the shock volume elements that are decades too small
  (their smoothed pressure is that of the hot neighbors), which pushes the gas
  ahead of the shock or drives u negative.
- Free surfaces and vacuum: without `hmax` the limit of fix disph/h follows the
  smoothing lengths (the ghost cutoff grows during the run), so an expansion into
  vacuum runs with the default keywords.  With a fixed `hmax` it runs until its
  outermost particles need h above it (t ~ 0.3-0.4 for hmax 0.3 here), then
  stops with a message naming the hmax needed.  Give `hmax` with `overflow clamp`: {clamp_summary}
  Without `hmax`, `overflow clamp` holds nobody (the limit grows first).  The
  limit is bounded by the box: a neighbor cutoff beyond twice the periodic box
  length is refused (it would multiply the ghost atoms without bound).
- Contacts: DISPH keeps the pressure exact across any mass ratio at equal
  spacing (SSPH's blip is 100-400 % there).  With equal masses, where the
  spacing and h jump across the contact by ratio^(1/D), DISPH's blip is several
  times smaller than SSPH's but grows with the ratio (tens of per cent at ratio
  10-100 in 2-D): the kernel sums of a particle then mix neighbors of very
  different volume.
- Neighbor number: the cubic spline with `gradient exact` pairs from NNGB ~ 64
  (3-D); the default TC92 gradient and the Wendland C2 kernel stay unpaired up to
  NNGB 200.
- Time step: the CFL factor 0.3 of `fix disph/dt` has a margin of ~2; a fixed step
  of 3 times the CFL step (Courant number ~1) or more drives u negative within a
  few steps (a clear error, after the *cflcheck* warning), 2 times is still
  accurate.
- Energy scale: both formulations are scale-free over the range tested (u scaled
  by 1e-200 .. 1e200 gives the same run in units of the sound speed)."""


DOC_NOTES = """## The tests

**Sedov-Taylor** (`sphdi.scenes.sedov`).  Unit periodic box, rho = 1,
P0 = 1e-6, E = 1 spread over the central particles with cubic-kernel weights
(h of the medium; ~NNGB particles), so the pressure ratio is the one quoted
(>= 1e8).  2-D n = {sedov2}, 3-D n = {sedov3} particles per unit length (hex / fcc
lattice), run until the self-similar shock radius is 0.3; `fix disph/h hmax 0.15`
(the evacuated centre needs h up to ~5 h0).  The exact solution is
`sphdi.exact.sedov` (Kamm & Timmes closed form, xi0 = 1.1517 in 3-D and 1.1538 in 2-D
for gamma = 5/3, checked against an ODE integration).  Measured: R_sim = radius
of the peak of the binned kernel mass density sum_j m_j W(r_ij, h_i) (bins of half a
spacing, parabola through the largest bin and its neighbors; the same estimator
for every scheme), L1(rho) = relative L1 error of that
profile for r < 1.2 R, the maximum of the scheme's own density (atom rho; for
DISPH rho = P/((gamma-1) u)) in units of rho2 = 4, and the energy error.
Accurate: |R_sim/R - 1| < 5 % and the scheme's density nowhere above 3 rho2.

**Noh** (`noh`).  Ball of radius 1, rho = 1, u = 1e-6, v = -1 radially, vacuum
outside (2-D n = {noh2}, 3-D n = {noh3}), to t = 0.6 (shock at r_s = 0.2;
`hgrow 2` for the free surface).  Post-shock density (16 in 2-D, 64 in 3-D) is the
median of the scheme's density over 0.3 r_s < r < 0.8 r_s; wall heating = u and
rho of the 10 innermost particles against u = 1/2 and rho_post.  Accurate:
post-shock density within 10 %.  In 3-D the sizes used here put only a few
pre-shock smoothing lengths inside r_s: every scheme is about 50 % low there, a
resolution limit (in 2-D the error falls with n, compare the quick and full
sizes).

**High-contrast contact** (`square_contrast`).  The hydrostatic square (2-D, P =
2.5, side 1/2) at density ratios 10, 100, 1000: *equal spacing, heavy* = one
lattice of n = {contact_n} per unit length, inner particles heavier by the ratio;
*equal mass, dense* = the inner lattice denser by sqrt(ratio) (scenes.square, n =
particles per unit length outside).  blip = max |P/P0 - 1| at t = 0 on the
unperturbed lattice; the dynamics run from the lattice jittered by 0.1 spacings to
t = {contact_t} (`hgrow 3`: SSPH with unequal masses needs a much larger h at the
interface).  corner retention / inside fraction as in `analysis.square_metrics`;
dt = the CFL step (first and smallest).  Accurate: blip < 5 % and corner
retention >= 0.5.

**Vacuum** (`blob`).  Ball of radius 1/4, rho = P = 1, vacuum around it (2-D n =
{blob2}, 3-D n = {blob3}), periodic box of side 3 (side {blob_box:g} for the runs to t = 1,
which must hold the front bound 4.1 and a support).  edge rho, P = median over the outer particle layer at
t = 0 (kernel deficiency); r_out/bound = outermost radius against R0 + 2 c0 t/(gamma-1)
(the vacuum front cannot be faster); rho/rho_kernel = the scheme's density over
the kernel mass density (1 for SSPH; DISPH's volume element (gamma-1) m u / P
against the particle distribution); median neighbors = particles inside 2h at
the end; clamped = particles held at the h limit by `overflow clamp` (largest
count of a step, and at the end; fix disph/h vector element 10, every step);
max 1/(n dV) (run) = the largest of fix disph/h's vector element 12 over the
steps.  Accurate: r_out/bound <= 1, energy error < 1 % and a median of at least
NNGB/2 neighbors.

**Resolution** (`nngb_case`, `graded_disc`).  NNGB from 16 to 200 in 3-D: uniform
gas at rest on an fcc lattice (n = {nngb_n}) jittered by 0.15 spacings, Balsara
switch, to t = 4 (5 sound crossings); "paired" = fraction of particles whose
nearest neighbor is closer than half the mean spacing a.  Accurate: paired < 5 %.
Graded disc: 2-D rings of {graded} particles, spacing ~ r from r = 1e-3 to 1
(h over 3 decades), uniform P, vacuum inside and outside; v/c and P measured on
the rings the edge rarefactions have not reached.  Accurate: v/c rms and median
|P/P0 - 1| below 5 %.

**Long run** and **time step**.  A settled glass at rest (`scenes.uniform`,
`lattice_kind='glass'`) for a fixed number of steps: energy error (max over the
run) and the spurious velocities in units of the sound speed.  Accurate: dE/E <
1e-3 and v_rms/c < 5 %.  Time step: the 2-D Sod tube (n_left = {dt_n}) with a
fixed step = factor x the CFL step of `fix disph/dt 0.3` at t = 0 (so factor 3.3
is a Courant number of 1); the tiny step runs 1000 steps.  Accurate: dE/E < 1e-3
and L1(rho) < 0.05.

**Energy scale.**  A uniform 2-D gas (jittered hex lattice, n = 32) with u scaled
by 10^k for 50 steps: the equations are scale-free, so the run must be the same
in units of the sound speed for any k that the floating-point range allows."""


def main(argv=None):
    import argparse

    parser = argparse.ArgumentParser(prog="python -m sphdi extremes", description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="the reduced sizes of the tests")
    parser.add_argument("--out", default="out/extremes", help="run directories and figures")
    parser.add_argument("--doc", default="doc/stability.md", help="the page to write ('' = none)")
    parser.add_argument("--only", nargs="*", choices=TESTS, help="a subset of the tests")
    parser.add_argument("--merge", action="store_true",
                        help="keep the records of the other tests from OUT/records.json (with --only)")
    parser.add_argument("--reuse", action="store_true",
                        help="read back run directories whose input script is unchanged instead of rerunning")
    parser.add_argument("--rewrite", action="store_true",
                        help="only rewrite the page from OUT/records.json (no runs)")
    args = parser.parse_args(argv)
    size = "quick" if args.quick else "full"
    saved = os.path.join(args.out, "records.json")
    if args.rewrite:
        with open(saved) as fh:
            old = json.load(fh)
        if isinstance(old, list):
            old = {"records": old}
        write_doc(old["records"], old.get("figures", {}), args.doc, old.get("size", size), args.out)
        print(f"wrote {args.doc}")
        return 0
    print(f"SPH-DI stability envelope, size {size}, output in {args.out}")
    records, figs = run_all(size, args.out, args.only, cache=run.RunCache() if args.reuse else None)
    if args.merge and args.only and (os.path.exists(saved) or (args.doc and os.path.exists(args.doc))):
        if os.path.exists(saved):
            with open(saved) as fh:
                old = json.load(fh)
        else:
            old = records_from_page(args.doc)
        if isinstance(old, list):
            old = {"records": old}
        redone = {r["test"] for r in records}
        kept = [r for r in old["records"] if r["test"] not in redone]
        order = {name: k for k, name in enumerate(dict.fromkeys(r["test"] for r in old["records"] + records))}
        records = sorted(kept + records, key=lambda r: order[r["test"]])
        figs = {**old.get("figures", {}), **figs}
    os.makedirs(args.out, exist_ok=True)
    with open(saved, "w") as fh:
        json.dump({"size": size, "records": records, "figures": figs}, fh, indent=1, default=float)
    if args.doc:
        write_doc(records, figs, args.doc, size, args.out)
        print(f"wrote {args.doc}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
