"""Figures of the validation (matplotlib, Agg backend), in the spirit of those of
Saitoh & Makino (2013): Sod profiles against the exact solution for each scheme side by side,
density maps of the Kelvin-Helmholtz and hydrostatic-square tests, and the KH
mode amplitude against time; and the figures of the stability envelope
(:mod:`sphdi.extremes`: Sedov, Noh, contacts, vacuum, pairing, graded disc).

:func:`sod_profiles` and :func:`density_maps` take a user's own snapshots (any
form :func:`sphdi.analysis.snapshot` reads: a run's snapshot, a dump, arrays)
or the records of :mod:`sphdi.validate` (with the in-memory ``scene`` /
``snapshot`` / ``maps`` fields); the others take records.  Each writes one
PNG; those two also return the data they drew.
"""
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from . import analysis  # noqa: E402
from .exact import noh, sedov  # noqa: E402
from .records import Validation  # noqa: E402

COLORS = {"disph": "tab:blue", "ssph": "tab:red", "sph/idealgas": "tab:green"}
LABELS = {"disph": "DISPH (pair disph disph)", "ssph": "SSPH (pair disph ssph)",
          "sph/idealgas": "sph/idealgas (LAMMPS SPH)"}


def _save(fig, path, dpi=110):
    fig.savefig(path, dpi=dpi, bbox_inches="tight")
    plt.close(fig)
    return str(path)


def _binned(x, y, edges):
    idx = np.digitize(x, edges) - 1
    ok = (idx >= 0) & (idx < len(edges) - 1)
    count = np.bincount(idx[ok], minlength=len(edges) - 1)
    total = np.bincount(idx[ok], weights=y[ok], minlength=len(edges) - 1)
    centres = 0.5 * (edges[1:] + edges[:-1])
    keep = count > 0
    return centres[keep], total[keep] / count[keep]


def _is_record_list(runs):
    return isinstance(runs, (list, tuple)) and bool(runs) and all(isinstance(r, Validation) for r in runs)


def _labelled(runs):
    """{label: item} of a user's argument: one item, a list of them, or a dict
    {label: item} (a snapshot dict is one item: it has positions "x")."""
    if isinstance(runs, dict) and "x" not in runs:
        return dict(runs)
    if isinstance(runs, (list, tuple)):
        return {f"snapshot {k + 1}": r for k, r in enumerate(runs)}
    return {"snapshot": runs}


def sod_profiles(runs, path, title=None, scene=None, t=None):
    """rho, P, vx against |x| of Sod tube snapshots, one column each.

    ``runs``: a user's snapshot, a list of them or a dict {label: snapshot}
    (any form :func:`sphdi.analysis.snapshot` reads) with ``scene`` the
    :func:`sphdi.scenes.sod` scene they started from and ``t`` their time
    (default: the snapshot's own); or the Sod records of one resolution of
    :mod:`sphdi.validate`.  Both halves of the mirrored tube are folded onto
    0 <= |x| < 1 (vx with the sign of x); grey dots are particles, the
    coloured line their mean in bins of 1/n_left, black the exact solution.

    Returns {"path": the PNG, "columns": one dict per column with label, t,
    the metrics of :func:`sphdi.analysis.sod_metrics`, and "binned": {"x": bin
    centres, "rho", "P", "vx": binned means}}."""
    if _is_record_list(runs):
        columns = [dict(label=LABELS.get(r.scheme, r.scheme), scheme=r.scheme, scene=r.scene, snap=r.snapshot, t=r.t,
                        metrics=vars(r), wall=r.wall)
                   for r in runs if r.snapshot is not None]
    else:
        if scene is None:
            raise ValueError("sod_profiles of a user's snapshot needs scene= (the Sod scene: its exact solution)")
        columns = []
        for label, snap in _labelled(runs).items():
            snap = analysis.snapshot(snap, scene)
            t_col = snap.time if t is None else t
            if t_col is None:
                raise ValueError(f"the time of snapshot {label!r} is unknown: give t=")
            columns.append(dict(label=label, scheme=label, scene=scene, snap=snap, t=t_col,
                                metrics=analysis.sod_metrics(scene, snap, t_col), wall=None))
    fig, axes = plt.subplots(3, len(columns), figsize=(4.2 * len(columns), 8.0), sharex=True, squeeze=False)
    out = {"path": None, "columns": []}
    for col, c in enumerate(columns):
        scene, t, m = c["scene"], c["t"], c["metrics"]
        snap = analysis.snapshot(c["snap"], scene)
        x = snap.x[:, 0]
        xa = np.abs(x)
        values = {"rho": snap.rho, "P": snap.P, "vx": np.sign(x) * snap.v[:, 0]}
        grid = np.linspace(0.0, 1.0, 2001)
        exact = analysis.sod_tube_exact(grid, t, scene.meta)
        ex = {"rho": exact["rho"], "P": exact["p"], "vx": exact["u"]}
        edges = np.linspace(0.0, 1.0, int(scene.meta["n_left"]) + 1)
        binned = {}
        for row, name in enumerate(("rho", "P", "vx")):
            ax = axes[row, col]
            ax.plot(xa, values[name], ",", color="0.6", rasterized=True)
            xc, binned[name] = _binned(xa, values[name], edges)
            ax.plot(xc, binned[name], "-", color=COLORS.get(c["scheme"], "k"), lw=1.2, label="particles, binned")
            ax.plot(grid, ex[name], "k-", lw=0.8, label="exact")
            ax.set_ylabel(name)
            if row == 1:
                xc_ = exact["x_contact"]
                ax.axvspan(xc_ - m["blip_halfwidth"], xc_ + m["blip_halfwidth"], color="orange", alpha=0.15,
                           label="blip window")
        binned["x"] = xc
        wall = f", wall {c['wall']:.0f} s" if c["wall"] is not None else ""
        axes[0, col].set_title(f"{c['label']}\n"
                               f"L1 rho {m['l1_rho']:.4f}, P {m['l1_p']:.4f}, vx {m['l1_vx']:.4f}\n"
                               f"blip {m['blip']:.3f}{wall}", fontsize=9)
        axes[-1, col].set_xlabel("|x|")
        axes[1, col].legend(fontsize=7, loc="upper right")
        out["columns"].append(dict(label=c["label"], t=t, binned=binned,
                                   **{k: m[k] for k in ("l1_rho", "l1_p", "l1_vx", "blip")}))
    scene0, t0 = columns[0]["scene"], columns[0]["t"]
    fig.suptitle(title or f"Sod shock tube, {scene0.dimension}-D, n_left = {scene0.meta['n_left']} "
                 f"({scene0.n} particles), gamma = {scene0.gamma:g}, t = {t0:g}", fontsize=11)
    out["path"] = _save(fig, path)
    return out


def sod_convergence(records, orders, path):
    """L1(rho), L1(P), L1(vx) against n_left, log-log, one line per scheme."""
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.8))
    for ax, key, name in zip(axes, ("l1_rho", "l1_p", "l1_vx"), ("L1(rho)", "L1(P)", "L1(vx)")):
        for scheme in COLORS:
            rs = sorted((r for r in records if r.test == "sod" and r.scheme == scheme and r.measured),
                        key=lambda r: r.n)
            if not rs:
                continue
            n = [r.n for r in rs]
            order = orders.get((rs[0].variant, scheme), {}).get(key)
            label = scheme + (f" (order {order:.2f})" if order is not None else "")
            ax.loglog(n, [getattr(r, key) for r in rs], "o-", color=COLORS[scheme], label=label)
        ax.set_xlabel("n_left (particles per unit length, dense side)")
        ax.set_title(name)
        ax.legend(fontsize=8)
        ax.grid(True, which="both", alpha=0.3)
    fig.suptitle("Sod shock tube: convergence of the L1 errors", fontsize=11)
    return _save(fig, path)


def _plane(snap, dimension, spacing_min=None, thickness=None):
    """x, y, rho and the particle spacing (m/rho)^(1/D) of the particles in a
    slab around the mid-plane (3-D) or of all particles (2-D)."""
    sel = np.ones(snap.n, dtype=bool)
    mass = snap.mass if snap.mass is not None else np.ones(snap.n)
    spacing = (mass / snap.rho) ** (1.0 / dimension)
    if dimension == 3:
        zlo, zhi = snap.box[2] if snap.box else (snap.x[:, 2].min(), snap.x[:, 2].max())
        zc = 0.5 * (zlo + zhi)
        thickness = thickness or min(zhi - zlo, 4.0 * (spacing_min or np.min(spacing)))
        sel = np.abs(snap.x[:, 2] - zc) <= 0.5 * thickness
        # a slab of thickness t shows t/spacing layers on top of each other
        spacing = spacing / np.sqrt(max(1.0, thickness / np.median(spacing[sel])))
    return snap.x[sel, 0], snap.x[sel, 1], snap.rho[sel], spacing[sel]


def _maps(item, scene):
    """{time: snapshot} of one row of maps: a snapshot, a list of them (keyed by
    their times, else 0, 1, ...) or a dict {time: snapshot}."""
    if isinstance(item, dict) and "x" not in item:
        return dict(item)
    snaps = [analysis.snapshot(s, scene) for s in (item if isinstance(item, (list, tuple)) else [item])]
    return {s.time if s.time is not None else k: s for k, s in enumerate(snaps)}


def density_maps(runs, path, title, vmin=None, vmax=None, time_label=None, scene=None):
    """Density maps: one row per run, one column per snapshot time.

    ``runs``: a user's snapshots -- one, a list (the columns of one row) or a
    dict {label: snapshot, list of snapshots or {time: snapshot}} (one row
    each) in any form :func:`sphdi.analysis.snapshot` reads; ``scene`` (if
    given) supplies the box, dimension and particle masses; or the records of
    :mod:`sphdi.validate` with their ``maps`` {time: snapshot}.  3-D runs
    show a slab around the mid-plane z.  The marker area is the particle's
    area (m/rho)^(2/D) (uniform when the mass is unknown).

    Returns {"path": the PNG, "panels": [{"label", "t", "x", "y", "rho"}, ...]}
    (row by row, the particles drawn)."""
    if _is_record_list(runs):
        rows = [(r.scheme, r.scene, r.maps) for r in runs if r.maps is not None]
    else:
        labelled = runs if isinstance(runs, dict) and "x" not in runs else {"snapshot": runs}
        rows = [(label, scene, _maps(item, scene)) for label, item in labelled.items()]
    times = sorted(rows[0][2])
    fig, axes = plt.subplots(len(rows), len(times), figsize=(2.9 * len(times), 2.9 * len(rows) + 0.6),
                             squeeze=False)
    panel_points = 2.9 * 72.0 * 0.8    # panel width in points
    out = {"path": None, "panels": []}
    for row, (label, row_scene, maps) in enumerate(rows):
        for col, t in enumerate(times):
            ax = axes[row, col]
            snap = analysis.snapshot(maps[t], row_scene)
            box = row_scene.box if row_scene is not None else snap.box
            if box is None:
                box = [(snap.x[:, d].min(), snap.x[:, d].max()) for d in range(3)]
            dimension = row_scene.dimension if row_scene is not None else (
                3 if np.ptp(snap.x[:, 2]) > 0 else 2)
            x, y, rho, spacing = _plane(snap, dimension, (row_scene.meta.get("spacing_min")
                                                          if row_scene is not None else None))
            width = box[0][1] - box[0][0]
            size = (panel_points * spacing / width) ** 2   # marker area ~ particle area
            order = np.argsort(rho)                         # dense particles on top
            im = ax.scatter(x[order], y[order], c=rho[order], s=size[order], cmap="viridis", vmin=vmin,
                            vmax=vmax, linewidths=0, rasterized=True)
            ax.set_xlim(box[0])
            ax.set_ylim(box[1])
            ax.set_aspect("equal")
            ax.set_xticks([])
            ax.set_yticks([])
            text = time_label(t) if time_label else f"t = {t:g}"
            ax.set_title(f"{label}, {text}", fontsize=9)
            out["panels"].append(dict(label=label, t=t, x=x, y=y, rho=rho))
    fig.colorbar(im, ax=axes, shrink=0.8, label="density")
    fig.suptitle(title, fontsize=11)
    out["path"] = _save(fig, path)
    return out


def kh_amplitude(records, path, title):
    """M(t)/M(0) against t/tau_KH for every run, and the linear-theory growth
    M(0) exp(2 pi t / tau_KH) of a vortex sheet."""
    fig, ax = plt.subplots(figsize=(7, 4.5))
    styles = ["-", "--", ":", "-."]
    recs = [r for r in records if r.measured]
    ns = sorted({r.n for r in recs})
    for r in recs:
        t = np.asarray(r.t) / r.tau_kh
        ax.semilogy(t, np.asarray(r.M) / r.M0, styles[ns.index(r.n) % 4], color=COLORS[r.scheme],
                    label=f"{r.scheme} {r.variant} n={r.n} (N={r.N})")
    tl = np.linspace(0, 1.0, 50)
    ax.semilogy(tl, np.exp(2 * np.pi * tl), "k-", lw=0.6, label="linear theory exp(2 pi t/tau)")
    ax.set_ylim(0.05, 50)
    ax.set_xlabel("t / tau_KH")
    ax.set_ylabel("M(t) / M(0)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    ax.set_title(title, fontsize=10)
    return _save(fig, path)


def mcnally_amplitude(records, t_ref, M_ref, path):
    """M(t) against t with the reference of McNally et al. (2012)."""
    fig, ax = plt.subplots(figsize=(7, 4.5))
    styles = ["-", "--", ":", "-."]
    recs = [r for r in records if r.measured]
    ns = sorted({r.n for r in recs})
    for r in recs:
        ax.semilogy(r.t, r.M, styles[ns.index(r.n) % 4], color=COLORS[r.scheme],
                    label=f"{r.scheme} n={r.n} (N={r.N}): dev {100 * r.deviation:.0f}%")
    ax.semilogy(t_ref, M_ref, "ko", ms=3, label="McNally et al. 2012 reference")
    ax.axvspan(0.5, 1.5, color="0.9", zorder=-1)
    ax.set_xlabel("t")
    ax.set_ylabel("mode amplitude M")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    ax.set_title("KH test of McNally, Lyra & Passy (2012), 2-D (dev = max |M/M_ref - 1| in the grey window)",
                 fontsize=9)
    return _save(fig, path)


def pancake_profiles(profiles, path):
    """Density, peculiar velocity and temperature of the Zel'dovich pancake along
    the wave at each dumped redshift (columns), every particle of each formulation
    against the exact solution before the caustic.  ``profiles``: {formulation:
    (scene, {z: frame})} as :func:`sphdi.pancake.campaign` collects them."""
    from . import pancake

    redshifts = sorted(next(iter(profiles.values()))[1], reverse=True)
    fig, axes = plt.subplots(3, len(redshifts), figsize=(4.2 * len(redshifts), 9.5), squeeze=False)
    for formulation, (scene, frames) in profiles.items():
        meta = scene.meta
        cosmology = meta["cosmology"]
        box, centre = meta["box_size"], meta["centre"]
        rho_mean = cosmology.mean_matter_density * cosmology.Omega_b / cosmology.Omega_m   # of the gas
        for col, z in enumerate(redshifts):
            frame, a = pancake.gas_frame(scene, frames[z]), 1.0 / (1.0 + z)
            r = np.mod(frame["x"] - centre + 0.5 * box, box) - 0.5 * box
            style = dict(s=4, color=COLORS[formulation], label=LABELS[formulation], alpha=0.6, lw=0)
            axes[0, col].scatter(r, frame["rho"] / rho_mean, **style)
            axes[1, col].scatter(r, frame["vx"], **style)
            axes[2, col].scatter(r, pancake.temperature(scene, frame), **style)
            if a < meta["caustic_scale_factor"] and formulation == next(iter(profiles)):
                ex = pancake.gas_frame(scene, pancake.exact(scene, a))
                order = np.argsort(pancake.gas_frame(scene, {"q": meta["q"]})["q"])
                xr = np.mod(ex["x"][order] - centre + 0.5 * box, box) - 0.5 * box
                for row, key, scale in ((0, "rho", 1.0 / rho_mean), (1, "v", 1.0), (2, "temperature", 1.0)):
                    axes[row, col].plot(xr, ex[key][order] * scale, "k-", lw=1, zorder=3, label="Zel'dovich (exact)")
            axes[0, col].set_title(f"z = {z:g}")
    for col in range(len(redshifts)):
        axes[0, col].set_yscale("log")
        axes[2, col].set_yscale("log")
        axes[2, col].set_xlabel("x - x_c (comoving Mpc/h)")
    axes[0, 0].set_ylabel("rho / rho_mean")
    axes[1, 0].set_ylabel("peculiar v_x (km/s)")
    axes[2, 0].set_ylabel("T (K)")
    axes[0, 0].legend(fontsize=7, markerscale=3)
    scene = next(iter(profiles.values()))[0]
    matter = (f", gas (baryon fraction {scene.meta['baryon_fraction']:g}) and dark matter"
              if "dark_matter" in scene.meta["types"] else "")
    fig.suptitle(f"Zel'dovich pancake (Einstein-de Sitter, 64 Mpc/h, z_c = 1, T_i = 100 K{matter})")
    return _save(fig, path)


# ---------------------------------------------------------------------------
# Figures of the stability envelope (sphdi.extremes): ``entries`` are the
# tuples its cases append to ``figures``
# ---------------------------------------------------------------------------


def sedov_blast(entries, path):
    """The Sedov-Taylor density profiles of :func:`sphdi.extremes.sedov_case`, one panel per dimension and scheme."""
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
    _save(fig, path, dpi=100)


def noh_implosion(entries, path):
    """The Noh density and energy profiles of :func:`sphdi.extremes.noh_case` against the exact solution."""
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
    _save(fig, path, dpi=100)


def contact_positions(entries, path):
    """The final positions of the high-contrast squares of :func:`sphdi.extremes.contact_case`."""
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
    _save(fig, path, dpi=100)


def pairing_histograms(entries, path):
    """The nearest-neighbor histograms of :func:`sphdi.extremes.nngb_case`, one panel per kernel."""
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
    _save(fig, path, dpi=100)


def graded_disc(entries, path):
    """h, |v|/c and P against r of the graded discs of :func:`sphdi.extremes.graded_case`."""
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.3))
    for _, scheme, r, v_over_c, h, p, _middle, _scene in entries:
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
    _save(fig, path, dpi=100)


def vacuum_expansion(entries, path):
    """P and rho against r of the gas balls of :func:`sphdi.extremes.blob_case`."""
    fig, axes = plt.subplots(1, len(entries), figsize=(3.6 * len(entries), 3.2), squeeze=False)
    for k, (_, dim, scheme, snap, scene, t) in enumerate(entries):
        r = analysis.radius(snap, dim)
        ax = axes[0, k]
        ax.semilogy(r, snap["c_st[3]"], ",", rasterized=True, label="P")
        ax.semilogy(r, snap["c_rho"], ",", rasterized=True, label="rho")
        ax.axvline(scene.meta["radius"] + scene.meta["front_speed"] * t, color="k", lw=0.8)
        ax.set_title(f"{dim}-D {scheme}, t = {t:g}", fontsize=9)
        ax.set_xlabel("r")
    axes[0, 0].legend(fontsize=7, markerscale=20)
    fig.suptitle("Gas ball expanding into vacuum (line: vacuum front bound R0 + 2 c0 t/(gamma-1))", fontsize=10)
    _save(fig, path, dpi=100)


def temperature_density(snapshot_paths, path, title=""):
    """The gas temperature-density diagram of SWIFT-layout snapshots (one panel
    each): log T (K) against log rho / rho_mean of the gas, a 2-D histogram of the
    particles.  ``snapshot_paths``: {label: path of a snapshot}."""
    from . import snapshots, units

    fig, axes = plt.subplots(1, len(snapshot_paths), figsize=(4.6 * len(snapshot_paths), 4.0), squeeze=False)
    for ax, (label, snapshot_path) in zip(axes[0], snapshot_paths.items()):
        snap = snapshots.read_snapshot(snapshot_path)
        gas = snap.particles[snapshots.GAS]
        rho = gas["Densities"] / (gas["Masses"].sum() / np.prod(snap.box))
        temperature = units.temperature_from_internal_energy(gas["InternalEnergies"], snap.mu, snap.gamma)
        counts, xe, ye = np.histogram2d(np.log10(rho), np.log10(temperature), bins=80)
        ax.pcolormesh(xe, ye, np.log10(np.where(counts > 0, counts, np.nan)).T, cmap="viridis", shading="flat")
        ax.set_xlabel("log10 rho_gas / <rho_gas>")
        ax.set_title(f"{label} ({len(rho)} gas particles)", fontsize=9)
    axes[0, 0].set_ylabel(f"log10 T (K), mu = {snap.mu:g}")
    fig.suptitle(f"Gas temperature-density diagram, {title}")
    return _save(fig, path)


def projected_density(snapshot_path, path, title="", bins=None, smoothing=1.5):
    """Projected (along z) mass density maps of the gas and of the dark matter of a
    SWIFT-layout snapshot: log10 of the surface density over its mean, the particle
    masses binned on a bins^2 grid (default 4 per mean spacing of a species) and
    smoothed by a periodic Gaussian of ``smoothing`` pixels (the same for both
    species, against the shot noise of a few particles per pixel)."""
    from . import snapshots

    snap = snapshots.read_snapshot(snapshot_path)
    box = snap.box
    n_side = round(len(snap.particles[snapshots.DARK_MATTER]["Masses"]) ** (1.0 / 3.0))
    bins = bins or 4 * n_side
    k = np.fft.fftfreq(bins)
    kernel = np.exp(-2.0 * (np.pi * smoothing) ** 2 * (k[:, None] ** 2 + k[None, :] ** 2))
    fig, axes = plt.subplots(1, 2, figsize=(10.0, 4.8))
    for ax, (ptype, name) in zip(axes, ((snapshots.GAS, "gas"), (snapshots.DARK_MATTER, "dark matter"))):
        p = snap.particles[ptype]
        sigma, _, _ = np.histogram2d(p["Coordinates"][:, 0], p["Coordinates"][:, 1], bins=bins,
                                     range=((0, box[0]), (0, box[1])), weights=p["Masses"])
        sigma = np.fft.ifft2(np.fft.fft2(sigma) * kernel).real
        sigma = sigma / sigma.mean()
        image = ax.imshow(np.log10(np.maximum(sigma, 1e-2)).T, origin="lower", extent=(0, box[0], 0, box[1]),
                          cmap="magma", vmin=-1.0, vmax=1.5)
        ax.set_title(f"{name} ({len(p['Masses'])} particles)")
        ax.set_xlabel("x (comoving Mpc)")
    axes[0].set_ylabel("y (comoving Mpc)")
    fig.colorbar(image, ax=axes, label="log10 Sigma / <Sigma>", shrink=0.85)
    fig.suptitle(f"Projected density, {title}")
    return _save(fig, path)
