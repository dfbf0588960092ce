"""Stability envelope of SPH-DI: runs every extreme case and writes doc/stability.md.

    python -m sphdi extremes [--quick] [--out out/extremes] [--doc doc/stability.md]
                             [--only TEST ... [--merge]] [--reuse] [--rewrite]

(also ``python -m sphdi.extremes``).  Tests (``--only``): sedov, noh, contact,
vacuum, resolution, long, timestep, scale; the page's records are kept beside it
(doc/stability.records.json): ``--merge`` keeps the other tests' records,
``--rewrite`` only rewrites the page's generated blocks from them.
The scenes are those of :mod:`sphdi.scenes.extreme`; each case is a LAMMPS input
written by :func:`sphdi.run.input_script` (plus the extra dump columns, fix
disph/h and pair keywords of :func:`case_script`) and run by the venv's ``lmp``
in its own process (:func:`run_case`), so that a LAMMPS error ends that case only
and is recorded with its message.  Each ``*_case`` function returns a record
of its kind (:mod:`sphdi.records`: what was run, the test, scheme, parameter,
N, steps and wall time; how it ended, accurate|stable|failed and why; what it
measured); :func:`write_doc` fills the
generated blocks of the page with them (the prose around them is written there).
``--quick`` uses the reduced sizes that ``unittest/python/test_extremes.py``
asserts; the default is the full size (minutes, not run in CI).
"""
import dataclasses
import os
import re
import sys

import numpy as np

from . import analysis, docs, lammps_data, run, scenes, sph
from .exact import noh, sedov
from .records import Contact, Graded, LongRun, Noh, Pairing, Scale, Sedov, TimeStep, Vacuum
from .records import load as load_file
from .records import save as save_file
from .tables import envelope_summary, envelope_table, fmt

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


def _short(message):
    """A LAMMPS ERROR/WARNING line without its prefix and source location."""
    message = re.sub(r"\s*\(src/[^)]*\)", "", message)
    return re.sub(r"^(ERROR|WARNING)( on proc \d+)?: ", "", message).strip()


def record(cls, test, scheme, param, scene, case, outcome, why, **measured):
    """The record of kind ``cls`` (:mod:`sphdi.records`) of ``case`` on ``scene``."""
    return cls(test=test, scheme=scheme, param=param, N=scene.n, outcome=outcome, why=why,
               wall=case.wall if case is not None else 0.0, steps=case.steps if case is not None else 0,
               error=case.error if case is not None else None,
               warnings=[_short(w) for w in case.warnings] if case is not None else [], **measured)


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


def sedov_case(dimension, n, scheme, pair_extra, out, r_final=0.3, figures=None, cache=None, options=None,
               nprocs=1):
    scene = scenes.sedov(n=n, dimension=dimension)
    t_end = float(sedov.shock_time(r_final, dimension=dimension, gamma=scene.gamma))
    label = scheme_label(scheme, pair_extra)
    workdir = os.path.join(out, "runs", f"sedov{dimension}d_n{n}_{label.replace(' ', '_')}")
    case = run_case(scene, scheme, [t_end], workdir, options=options, fix_h_extra="hmax 0.15", pair_extra=pair_extra,
                    cache=cache, nprocs=nprocs)
    param = f"{dimension}-D, P ratio {scene.meta['pressure_ratio']:.1e}"
    bad, why = _failed(case)
    if bad:
        return record(Sedov, "sedov", label, param, scene, case, "failed", why)
    snap = case.snapshots[-1]
    t = float(case.thermo["time"][-1])
    R = float(sedov.shock_radius(t, dimension=dimension, gamma=scene.gamma))
    r = analysis.radius(snap, dimension)
    rho_k = analysis.kernel_density(snap, scene)
    edges = np.arange(0.0, 0.5, 0.5 * scene.meta["spacing"])
    rc, rho_b = analysis.binned(r, rho_k, edges)
    R_sim = analysis.peak_position(rc, rho_b)
    exact = sedov.profile(rc, t, dimension=dimension, gamma=scene.gamma)["rho"]
    inside = rc < 1.2 * R
    l1 = float(np.sum(np.abs(rho_b[inside] - exact[inside])) / np.sum(exact[inside]))
    rho2 = (scene.gamma + 1) / (scene.gamma - 1)
    internal_max = float(np.max(snap["c_rho"]) / rho2)
    err = R_sim / R - 1.0
    # the same estimator applied to the exact profile smoothed with the cubic spline at the particles' h
    # (the kernel density's view of a perfect solution): its peak R_smooth sits behind R by ~h
    _, h_b = analysis.binned(r, snap["c_st[1]"], edges)
    smooth = analysis.smoothed_radial(lambda x: sedov.profile(x, t, dimension=dimension, gamma=scene.gamma)["rho"],
                                      rc, h_b, dimension)
    R_smooth = analysis.peak_position(rc, smooth)
    l1_smooth = float(np.sum(np.abs(rho_b[inside] - smooth[inside])) / np.sum(smooth[inside]))
    # the shock's position in mass: the ambient ball holding the particles hotter than half the post-shock u
    post = sedov.profile(np.array([R * (1.0 - 1e-9)]), t, dimension=dimension, gamma=scene.gamma)
    u_post = float(post["p"][0] / ((scene.gamma - 1.0) * post["rho"][0]))
    R_mass = analysis.shocked_radius(snap["c_e"] / scene.mass[0], scene.mass[0], u_post, scene.meta["rho"], dimension)
    numbers = dict(radius_error=err, radius_error_smoothed=R_sim / R_smooth - 1.0, estimator_bias=R_smooth / R - 1.0,
                   radius_error_mass=R_mass / R - 1.0,
                   l1_rho=l1, l1_rho_smoothed=l1_smooth, peak_rho=float(rho_b.max() / rho2),
                   internal_rho_max=internal_max,
                   conditioning=analysis.conditioning(snap, scene),
                   conditioning_t0=analysis.conditioning(case.snapshots[0], scene),
                   energy_error=analysis.energy_error(case.thermo))
    if abs(err) < 0.05 and internal_max < 3.0:
        outcome, why = "accurate", ""
    else:
        why = []
        if abs(err) >= 0.05:
            why.append(f"shock {'ahead' if err > 0 else 'behind'} by {abs(err):.0%}")
        if internal_max >= 3.0:
            why.append(f"volume-element density up to {internal_max:.3g} rho2 in the cold gas")
        outcome, why = "stable", "; ".join(why)
    rec = record(Sedov, "sedov", label, param, scene, case, outcome, why, **numbers)
    if figures is not None:
        figures.append(("sedov", dimension, label, rc, rho_b, r, rho_k, snap["c_rho"], t, scene))
    return rec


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
        return record(Noh, "noh", label, param, scene, case, "failed", why)
    snap = case.snapshots[-1]
    t = float(case.thermo["time"][-1])
    r = analysis.radius(snap, dimension)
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
    numbers = dict(post_rho_error=dens, centre_rho_error=wall_rho, centre_u_error=wall_u, pre_rho_error=pre_err,
                   pre_u=u_pre, conditioning=analysis.conditioning(snap, scene),
                   energy_error=analysis.energy_error(case.thermo))
    if abs(dens) < 0.10:
        outcome, why = "accurate", f"wall heating: u {wall_u:+.0%}, rho {wall_rho:+.0%} at the centre"
    else:
        outcome, why = "stable", f"post-shock density off by {dens:+.0%}"
    rec = record(Noh, "noh", label, param, scene, case, outcome, why, **numbers)
    if figures is not None:
        figures.append(("noh", dimension, label, r, rho_int, u, t, scene))
    return rec


# ---------------------------------------------------------------------------
# 3. High-contrast contact
# ---------------------------------------------------------------------------


def contact_case(n, ratio, mode, scheme, out, t_end=1.0, jitter=0.1, figures=None, pair_extra="", cache=None):
    """The blip: max |P/P0 - 1| at t = 0 on the unperturbed lattice; the dynamics
    (shape, velocities, time step) from the lattice jittered by ``jitter``
    spacings, run to ``t_end``; ``pair_extra``: more pair disph keywords."""
    label = scheme_label(scheme, pair_extra)
    workdir = os.path.join(out, "runs", f"square_{mode}{ratio:g}_n{n}_{label.replace(' ', '_')}")
    # SSPH with unequal masses needs a larger h at the interface than at the start
    still = scenes.square_contrast(n=n, density_ratio=ratio, mode=mode)
    probe = run_steps(still, scheme, 0, workdir + "_t0", fix_h_extra="hgrow 3", pair_extra=pair_extra, cache=cache)
    p0 = still.meta["pressure"]
    blip0 = float(np.max(np.abs(probe.snapshots[0]["c_st[3]"] / p0 - 1.0))) if probe.snapshots else float("nan")
    scene = scenes.square_contrast(n=n, density_ratio=ratio, mode=mode, jitter=jitter, seed=1)
    case = run_case(scene, scheme, [t_end], workdir, fix_h_extra="hgrow 3", pair_extra=pair_extra, cache=cache)
    param = f"ratio {ratio:g} ({'equal spacing, heavy' if mode == 'mass' else 'equal mass, dense'})"
    dt = case.thermo.get("dt", np.array([np.nan])) if case.thermo else np.array([np.nan])
    bad, why = _failed(case)
    if bad:
        return record(Contact, "contact", label, param, scene, case, "failed", why, t_end=t_end, blip0=blip0)
    s0, s1 = case.snapshots[0], case.snapshots[-1]
    v = np.column_stack([s1["vx"], s1["vy"]])
    m = analysis.square_metrics(s0["x"], s0["y"], s1["x"], s1["y"], s0["type"] == 1, s1["c_st[3]"], v,
                                side=scene.meta["side"], p_true=p0)
    blip1 = float(np.max(np.abs(s1["c_st[3]"] / p0 - 1.0)))
    c_out = np.sqrt(scene.gamma * p0 / scene.meta.get("rho_out", 1.0))
    numbers = dict(t_end=t_end, blip0=blip0, blip_end=blip1, corner_retention=m["corner_retention"],
                   inside_fraction=m["inside_fraction"], v_rms=m["v_rms"] / c_out,
                   conditioning=analysis.conditioning(s1, scene), dt_first=float(dt[0]), dt_min=float(np.min(dt)))
    if m["corner_retention"] >= 0.5 and blip0 < 0.05:
        outcome, why = "accurate", ""
    else:
        why = []
        if blip0 >= 0.05:
            why.append(f"pressure blip {blip0:.0%} at t = 0")
        if m["corner_retention"] < 0.5:
            why.append(f"square rounds off (corner retention {m['corner_retention']:.2f})")
        outcome, why = "stable", "; ".join(why)
    rec = record(Contact, "contact", label, param, scene, case, outcome, why, **numbers)
    if figures is not None:
        figures.append(("contact", ratio, mode, label, s1, scene))
    return rec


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
        return record(Vacuum, "vacuum", scheme, param, scene, case, "failed", why)
    s0, s1 = case.snapshots[0], case.snapshots[-1]
    t = float(case.thermo["time"][-1])
    r = analysis.radius(s1, dimension)
    front = scene.meta["radius"] + scene.meta["front_speed"] * t
    # the outer layer of the initial state (the kernel sums miss neighbors there)
    r0 = analysis.radius(s0, dimension)
    edge0 = r0 > scene.meta["radius"] - 1.0 / n
    p = s1["c_st[3]"]
    rho_k1 = analysis.kernel_density(s1, scene)
    ratio1 = s1["c_rho"] / rho_k1
    numbers = dict(front=float(r.max() / front), energy_error=analysis.energy_error(case.thermo),
                   edge_rho0=float(np.median(s0["c_rho"][edge0]) / scene.meta["rho"]),
                   edge_p0=float(np.median(s0["c_st[3]"][edge0]) / scene.meta["pressure"]),
                   p_min=float(p.min() / scene.meta["pressure"]),
                   rho_kernel_max=float(ratio1.max()), rho_kernel_min=float(ratio1.min()),
                   conditioning=analysis.conditioning(s1, scene),
                   h_max=float(s1["c_st[1]"].max() / np.median(s0["c_st[1]"])),
                   neighbors=float(np.median(s1["c_st[12]"])))
    clamped_end = 0
    if case.fix_h is not None:
        clamped_end = int(case.fix_h["clamped"][-1])
        numbers.update(clamped_max=int(case.fix_h["clamped"].max()), clamped_end=clamped_end,
                       conditioning_run=float(case.fix_h["kappa"].max()))
    # a gas whose particles have lost most of their neighbors is no longer resolved
    nngb = sph.default_nngb(scene.dimension)
    resolved = numbers["neighbors"] >= 0.5 * nngb
    ok = numbers["front"] <= 1.0 and numbers["energy_error"] < 1e-2 and resolved
    outcome = "accurate" if ok else "stable"
    why = []
    if numbers["front"] > 1.0:
        why.append("front faster than 2c/(gamma-1)")
    if numbers["energy_error"] >= 1e-2:
        why.append("energy error")
    if not resolved:
        why.append(f"unresolved: median {numbers['neighbors']:g} neighbors (NNGB {nngb:g})")
    if clamped_end:
        why.append(f"{clamped_end} of {scene.n} particles held at the h limit at the end")
    why = "; ".join(why)
    rec = record(Vacuum, "vacuum", scheme, param, scene, case, outcome, why, **numbers)
    if figures is not None:
        figures.append(("blob", dimension, scheme, s1, scene, t))
    return rec


# ---------------------------------------------------------------------------
# 5. Resolution extremes
# ---------------------------------------------------------------------------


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
        return record(Pairing, "resolution", "disph", param, scene, case, "failed", why)
    s0, s1 = case.snapshots[0], case.snapshots[-1]
    d0 = analysis.nearest_neighbor_distance(s0, scene) / spacing
    d1 = analysis.nearest_neighbor_distance(s1, scene) / spacing
    c0 = np.sqrt(scene.gamma * 1.0)
    v = np.sqrt(s1["vx"] ** 2 + s1["vy"] ** 2 + s1["vz"] ** 2)
    paired = float(np.mean(d1 < 0.5))
    numbers = dict(paired=paired, paired0=float(np.mean(d0 < 0.5)), d_nn=float(np.median(d1)),
                   v_rms=float(np.sqrt(np.mean(v**2)) / c0), energy_error=analysis.energy_error(case.thermo),
                   dt=float(case.thermo["dt"][-1]))
    if paired > 0.05:
        outcome, why = "stable", f"pairing: {paired:.0%} of particles within 0.5 spacing of a neighbor"
    else:
        outcome, why = "accurate", ""
    rec = record(Pairing, "resolution", "disph", param, scene, case, outcome, why, **numbers)
    if figures is not None:
        figures.append(("nngb", nngb, label, d1))
    return rec


def graded_case(per_ring, scheme, out, t_end=0.3, figures=None, cache=None):

    scene = scenes.graded_disc(per_ring=per_ring)
    workdir = os.path.join(out, "runs", f"graded{per_ring}_{scheme}")
    case = run_case(scene, scheme, [t_end], workdir, fix_h_extra="hgrow 4", cache=cache)
    param = f"2-D, h over {scene.meta['h_ratio']:.0f}x"
    bad, why = _failed(case)
    if bad:
        return record(Graded, "resolution", scheme, param, scene, case, "failed", why)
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
    numbers = dict(h_ratio=float(h.max() / h.min()), middle_rings=int(middle.sum() / scene.meta["per_ring"]),
                   v_rms_middle=float(np.sqrt(np.mean((v[middle] / c_local[middle]) ** 2))),
                   p_error_middle=float(np.median(np.abs(s1["c_st[3]"][middle] / scene.meta["pressure"] - 1))),
                   energy_error=analysis.energy_error(case.thermo), steps_run=case.steps)
    ok = numbers["v_rms_middle"] < 0.05 and numbers["p_error_middle"] < 0.05
    rec = record(Graded, "resolution", scheme, param, scene, case, "accurate" if ok else "stable",
                 "" if ok else "equilibrium not kept", **numbers)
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


# the snapshot after the steps of steps_script (binary, as the run layer's)
FINAL_DUMP = "dump.1.bin"


def steps_script(scene, scheme, steps, options=None, pair_extra="", timestep=None, thermo_every=100,
                 fix_h_extra=""):
    """An input that runs a fixed number of steps (dumps before and after)."""
    options = dataclasses.replace(options or run.Options(), thermo_every=thermo_every)
    text = case_script(scene, scheme, [], options, fix_h_extra=fix_h_extra, timestep=timestep,
                       pair_extra=pair_extra)
    cols = COLUMNS + " " + EXTRA_COLUMNS
    return text + f"run {int(steps)}\nwrite_dump all custom {FINAL_DUMP} {cols}\n"


def run_steps(scene, scheme, steps, workdir, options=None, pair_extra="", timestep=None, timeout=3600,
              thermo_every=100, fix_h_extra="", cache=None):
    """Run ``steps`` steps (run.INITIAL_DUMP before, FINAL_DUMP after); like :func:`run_case`."""
    script = steps_script(scene, scheme, steps, options, pair_extra, timestep, thermo_every, fix_h_extra)
    return _launch(scene, script, workdir, 1, timeout, None, cache)


def _launch(scene, script, workdir, nprocs, timeout, times, cache):
    """Run ``script`` on ``scene`` in ``workdir`` (:func:`sphdi.run.run_script`);
    collect what it wrote: the snapshots at t = 0 and at ``times``, or (``times``
    None) run.INITIAL_DUMP and FINAL_DUMP."""
    os.makedirs(workdir, exist_ok=True)
    lammps_data.write_data(os.path.join(workdir, "scene.data"), scene)
    process = run.run_script(script, workdir, cache=cache, stale=("fix_h.txt",), nprocs=nprocs,
                             timeout=timeout, progress=False)
    log_path = os.path.join(workdir, "log.lammps")
    log = open(log_path).read() if os.path.exists(log_path) else ""
    lines = (log + "\n" + (process.error or "") + "\n" + process.output).splitlines()
    errors = [line.strip() for line in lines if line.lstrip().startswith("ERROR")]
    warnings = sorted({line.strip() for line in log.splitlines() if line.lstrip().startswith("WARNING")})
    names = (run.INITIAL_DUMP, FINAL_DUMP) if times is None else (run.initial_dump(workdir),)
    snapshots = [lammps_data.read_dump(os.path.join(workdir, name))[0]
                 for name in names if os.path.exists(os.path.join(workdir, name))]
    if times is not None:  # a run that stopped early has the snapshots it wrote
        snapshots += run.snapshots_at(workdir, times, strict=False)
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
        return record(LongRun, "long run", scheme, param, scene, case, "failed", why)
    s1 = case.snapshots[-1]
    c0 = float(np.sqrt(scene.gamma * (scene.gamma - 1.0) * scene.u[0]))
    v = np.sqrt(sum(s1[f"v{c}"] ** 2 for c in "xyz"[:dimension]))
    e = case.thermo["etotal"]
    numbers = dict(energy_error=analysis.energy_error(case.thermo), drift=float((e[-1] - e[0]) / e[0]),
                   v_rms=float(np.sqrt(np.mean(v**2)) / c0), v_max=float(v.max() / c0),
                   rho_scatter=float(np.std(s1["c_rho"]) / np.mean(s1["c_rho"])),
                   crossings=float(case.thermo["time"][-1] * c0))
    ok = numbers["energy_error"] < 1e-3 and numbers["v_rms"] < 0.05
    return record(LongRun, "long run", scheme, param, scene, case, "accurate" if ok else "stable",
                  "" if ok else "drift or spurious velocities", **numbers)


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
        return record(Scale, "energy scale", scheme, param, scene, case, "failed", why)
    s1 = case.snapshots[-1]
    c0 = float(np.sqrt(scene.gamma * (scene.gamma - 1.0) * scene.u[0]))
    v = np.sqrt(s1["vx"] ** 2 + s1["vy"] ** 2)
    return record(Scale, "energy scale", scheme, param, scene, case, "accurate", "",
                  v_rms=float(np.sqrt(np.mean(v**2)) / c0), energy_error=analysis.energy_error(case.thermo),
                  dt=float(case.thermo["dt"][-1] * c0))


def timestep_case(factor, scheme, out, n_left=64, t_end=0.1, cache=None):
    """2-D Sod tube with a fixed time step = factor x the CFL step of the initial state."""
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
        return record(TimeStep, "time step", scheme, param, scene, case, "failed", why, dt_cfl=dt_cfl)
    s1 = case.snapshots[-1]
    t = float(case.thermo["time"][-1])
    numbers = dict(dt_cfl=dt_cfl, energy_error=analysis.energy_error(case.thermo))
    if factor >= 0.01:
        sol = analysis.sod_tube_exact(s1["x"], t, scene.meta)
        numbers["l1_rho"] = float(np.mean(np.abs(s1["c_rho"] - sol["rho"])))
    ok = numbers["energy_error"] < 1e-3 and numbers.get("l1_rho", 0.0) < 0.05
    return record(TimeStep, "time step", scheme, param, scene, case, "accurate" if ok else "stable",
                  "" if ok else "energy error or wrong profile", **numbers)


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
    from . import plots  # matplotlib for the runs, not for the records and tables

    cfg = SIZES[size]
    only = set(only or TESTS)
    os.makedirs(out, exist_ok=True)
    records, figs = [], {}

    def add(rec):
        records.append(rec)
        log(f"  {rec.test:<10} {rec.scheme:<20} {rec.param:<40} N={rec.N:<7} "
            f"{rec.outcome:<9} {rec.wall:6.1f} s  {rec.why}")

    # the strong shocks: 2-D and 3-D, every scheme of SHOCK_SCHEMES
    for test, case, plot, caption in (("sedov", sedov_case, plots.sedov_blast, "Sedov-Taylor density profiles"),
                                      ("noh", noh_case, plots.noh_implosion, "Noh implosion profiles")):
        if test not in only:
            continue
        entries = []
        for dim in (2, 3):
            for scheme, extra in SHOCK_SCHEMES:
                add(case(dim, cfg[test][dim], scheme, extra, out, figures=entries, cache=cache))
        if entries:
            plot(entries, os.path.join(out, f"{test}.png"))
            figs[caption] = f"{test}.png"
    if "contact" in only:
        entries = []
        for ratio in (10, 100, 1000):
            for scheme, _ in CONTACT_SCHEMES:
                add(contact_case(cfg["contact_n"], ratio, "mass", scheme, out, t_end=cfg["contact_t"],
                                 figures=entries, cache=cache))
        for ratio, n in cfg["contact_spacing"]:
            for scheme, _ in CONTACT_SCHEMES:
                add(contact_case(n, ratio, "spacing", scheme, out, t_end=cfg["contact_t"], figures=entries,
                                 cache=cache))
        if entries:
            plots.contact_positions(entries, os.path.join(out, "contact.png"))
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
            plots.vacuum_expansion(entries, os.path.join(out, "blob.png"))
            figs["Expansion into vacuum"] = "blob.png"
    if "resolution" in only:
        entries = []
        for kernel, gradient in KERNELS:
            for nngb in cfg["nngb"]:
                add(nngb_case(cfg["nngb_n"], nngb, kernel, gradient, out, figures=entries, cache=cache))
        if entries:
            plots.pairing_histograms(entries, os.path.join(out, "pairing.png"))
            figs["Pair-separation histograms"] = "pairing.png"
        entries = []
        for scheme, _ in CONTACT_SCHEMES:
            add(graded_case(cfg["graded"], scheme, out, figures=entries, cache=cache))
        if entries:
            plots.graded_disc(entries, os.path.join(out, "graded.png"))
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

REMEDIES = [
    (r"need a smoothing length above the limit",
     "a particle needs h above the cap of fix disph/h (free surface at the start, expansion into "
     "vacuum, evacuated blast centre): give the `hgrow` or `hmax` the message names; for an expansion "
     "into vacuum use `overflow clamp` with an `hmax` (the outermost particles keep h = hmax and the "
     "neighbors they have), or continue in several shorter runs (each run re-derives the cap)"),
    (r"unresolved: median",
     "`overflow clamp` with a cap far below what the expansion needs (the default `hgrow`, 1.1 x the "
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


def findings(records):
    out = []
    for pattern, text in REMEDIES:
        hits = [r for r in records if re.search(pattern, r.why or "")]
        if hits:
            where = ", ".join(sorted({f"{r.test} {r.scheme} ({r.param})" for r in hits}))
            out.append(f"- {text}. Seen in: {where}.")
    return "\n".join(out) if out else "- none"


def clamp_summary(records):
    """The sentence of the advice on the vacuum runs with hmax and overflow clamp."""
    runs = [r for r in records if r.test == "vacuum" and "hmax" in r.param and "clamp" in r.param]
    if not runs:
        return "the outermost particles keep h = hmax (not measured at this size)."
    ok = [r for r in runs if r.outcome == "accurate"]
    if not ok:
        return "the runs to t = 1 did not stay accurate (see the table)."

    def span(field):
        values = [getattr(r, field) for r in ok]
        return f"{fmt(min(values))}-{fmt(max(values))}"

    held = [r.clamped_end / r.N for r in ok]
    return (f"{len(ok)} of {len(runs)} runs to t = 1 (2-D and 3-D, both schemes) stay accurate, with an "
            f"energy error of {span('energy_error')}, r_out/bound {span('front')}, h up to "
            f"{span('h_max')} h0, and {min(held):.0%}-{max(held):.0%} of the particles (the outermost) "
            f"held at hmax at the end while the median particle keeps {span('neighbors')} "
            "neighbors.")


def sizes(size):
    """The sentence of the page that says how large the runs were."""
    cfg = SIZES[size]
    command = "python -m sphdi extremes" + (" --quick" if size == "quick" else "")
    spacing = ", ".join(f"{n} at ratio {ratio}" for ratio, n in cfg["contact_spacing"])
    dim, n, steps = cfg["longrun"]
    return (f"Size *{size}* (`{command}`), particles per unit length n: Sedov-Taylor {cfg['sedov'][2]} (2-D) "
            f"and {cfg['sedov'][3]} (3-D), Noh {cfg['noh'][2]} and {cfg['noh'][3]}, the vacuum ball "
            f"{cfg['blob'][2]} and {cfg['blob'][3]}; the high-contrast contact {cfg['contact_n']} (equal "
            f"spacing; equal mass: {spacing}) to t = {cfg['contact_t']:g}; the NNGB runs {cfg['nngb_n']} (3-D, "
            f"NNGB {', '.join(map(str, cfg['nngb']))}); the graded disc {cfg['graded']} particles per ring; the "
            f"long run {n} ({dim}-D, {steps} steps); the time-step tube n_left = {cfg['dt_n']}.")


BLOCK_BEGIN = "<!-- begin: written by python -m sphdi extremes ({}) -->"
BLOCK_END = "<!-- end: {} -->"


def write_doc(records, figs, path, size, out):
    """Fill the generated blocks of the page ``path`` (doc/stability.md: the prose
    around them is written by hand) from ``records``, and write the records beside
    it (:func:`records_path`)."""
    rel = os.path.relpath(out, os.path.dirname(os.path.abspath(path)) or ".")
    figures = [f"Written to `{out}/` (not in the repository):", ""]
    figures += [f"- {name}: `{rel}/{file}`" for name, file in figs.items()] if figs else ["- none"]
    blocks = {"sizes": sizes(size), "envelope": envelope_summary(records), "table": envelope_table(records),
              "findings": findings(records), "clamp": clamp_summary(records), "figures": "\n".join(figures)}
    for name, body in blocks.items():
        docs.fill_block(path, BLOCK_BEGIN.format(name), BLOCK_END.format(name), body)
    save_records(records_path(path), size, records, figs)


def records_path(doc):
    """The records of the page ``doc``, beside it: stability.md -> stability.records.json."""
    return os.path.splitext(doc)[0] + ".records.json"


def save_records(path, size, records, figs):
    """``records`` (:mod:`sphdi.records`), their size and figures, as JSON."""
    save_file(path, records, size=size, figures=figs)


def load_records(path):
    """(size, records, figures) of a file written by :func:`save_records`."""
    records, saved = load_file(path)
    return saved["size"], records, saved["figures"]


def merge(old, new):
    """The records ``old`` with those of every test of ``new`` replaced by ``new``'s,
    the tests in the order they had."""
    redone = {r.test for r in new}
    order = {name: k for k, name in enumerate(dict.fromkeys(r.test for r in old + new))}
    return sorted([r for r in old if r.test not in redone] + new, key=lambda r: order[r.test])


def main(argv=None):
    import argparse

    parser = argparse.ArgumentParser(prog="python -m sphdi extremes", description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="the reduced sizes of the tests")
    parser.add_argument("--out", default="out/extremes", help="run directories and figures")
    parser.add_argument("--doc", default="doc/stability.md",
                        help="the page whose generated blocks to fill ('' = none); its records are kept beside it")
    parser.add_argument("--only", nargs="*", choices=TESTS, help="a subset of the tests")
    parser.add_argument("--merge", action="store_true",
                        help="keep the records of the other tests (those beside DOC, or OUT/records.json without "
                             "a DOC); with --only")
    parser.add_argument("--reuse", action="store_true",
                        help="read back run directories whose input script is unchanged instead of rerunning")
    parser.add_argument("--rewrite", action="store_true",
                        help="only rewrite the page's blocks from its records (no runs)")
    args = parser.parse_args(argv)
    size = "quick" if args.quick else "full"
    saved = records_path(args.doc) if args.doc else os.path.join(args.out, "records.json")
    if args.rewrite:
        if not args.doc:
            parser.error("--rewrite needs a --doc")
        saved_size, records, figs = load_records(saved)
        write_doc(records, figs, args.doc, saved_size, args.out)
        print(f"wrote {args.doc}")
        return 0
    print(f"SPH-DI stability envelope, size {size}, output in {args.out}")
    records, figs = run_all(size, args.out, args.only, cache=run.RunCache() if args.reuse else None)
    if args.merge and args.only:
        if not os.path.exists(saved):
            parser.error(f"--merge: no records to merge into ({saved} does not exist)")
        _, old, old_figs = load_records(saved)
        records, figs = merge(old, records), {**old_figs, **figs}
    save_records(os.path.join(args.out, "records.json"), size, records, figs)
    if args.doc:
        write_doc(records, figs, args.doc, size, args.out)
        print(f"wrote {args.doc}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
