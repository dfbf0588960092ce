"""Validation of SPH-DI against the three standard tests of density-independent SPH
(doc/theory.md, section 8).

Each case runs the *same initial particles* with every scheme that applies:

- ``disph``:        ``pair_style disph disph`` (density-independent SPH)
- ``ssph``:         ``pair_style disph ssph``  (standard grad-h SPH)
- ``sph/idealgas``: LAMMPS' own ``sph/rhosum`` + ``sph/idealgas`` (gamma hard-wired
  to 1.4, so it takes part in the gamma = 1.4 Sod test only)

and measures what those tests judge a scheme by:

- :func:`sod`: 3-D Sod shock tube (rho, P = 1, 1 | 0.125, 0.1; gamma = 1.4; t = 0.2):
  L1 errors of rho, P and vx against the exact Riemann solution, the pressure blip
  at the contact discontinuity, energy conservation; several resolutions and the
  observed convergence order.
- :func:`kh`: the sharp 4:1 Kelvin-Helmholtz instability (rho 4 | 1, P = 2.5,
  gamma = 5/3, shear +-0.5) in 2-D, a thin 3-D slab and a 3-D cube: the mode
  amplitude M(t) at 1, 2, 3 tau_KH against linear growth.
- :func:`mcnally`: the well-posed KH test of McNally, Lyra & Passy (2012): M(t)
  against their reference for 0.5 <= t <= 1.5.
- :func:`square`: hydrostatic square (rho 4 | 1, P = 2.5, gamma = 5/3) in 2-D and
  a 3-D cube: inside fraction, corner retention, intruders, v_rms, L1(P - 2.5) at
  t = 1, 2, 4.

Every case returns a list of records (:mod:`sphdi.records`: what was run and
what the metrics of :mod:`sphdi.analysis` measured; written as JSON), the
figures are drawn by :mod:`sphdi.plots` and the tables by :mod:`sphdi.tables`;
the claims for DISPH are the list :data:`CLAIMS` evaluated on the records.
``python -m sphdi validate ...`` and ``python -m sphdi demo`` are the command lines.
"""
import dataclasses
import os
import shutil
import time
from pathlib import Path

import numpy as np

from . import analysis, docs, run, scenes, sph, tables
from .records import KH, SCHEMES, McNally, Sod, Square, SquareState
from .records import load as load_file
from .records import save as save_file

NOT_APPLICABLE = ("n/a: pair sph/idealgas is hard-wired to gamma = 1.4 and cannot represent "
                  "gamma = 5/3")

# default resolutions of `validate` (make validate) and of the demo
SOD_N = (32, 64, 128, 256)
DEMO_SOD_N = 128
KH_2D_N = (32, 64)
KH_SLAB_N = (32,)
KH_CUBE_N = (24,)
KH_SMOOTH_N = (64, 128)    # the 4:1 contrast with McNally's smoothed interfaces
MCNALLY_N = (64, 128, 256)
MCNALLY_LARGEST_SCHEMES = ("disph",)   # schemes run at the largest McNally resolution (cost)
SQUARE_2D_N = (32, 64)
SQUARE_3D_N = (16, 24)


def mcnally_reference_path():
    """The McNally et al. (2012) reference table: $SPHDI_MCNALLY_REFERENCE, else
    /work/shared/reference/, else reference/ of the repository."""
    candidates = [os.environ.get("SPHDI_MCNALLY_REFERENCE"),
                  "/work/shared/reference/mcnally2012_kh_mode_amplitude.txt",
                  str(Path(__file__).resolve().parents[2] / "reference" / "mcnally2012_kh_mode_amplitude.txt")]
    for c in candidates:
        if c and os.path.exists(c):
            return c
    raise FileNotFoundError("McNally et al. (2012) reference table not found; set SPHDI_MCNALLY_REFERENCE")


def _slug(scheme):
    return scheme.replace("/", "_")


# Scheme options of the tests (see doc/validation.md for why).  Sod and the square
# use the defaults of run.Options (alpha = 1, beta = 3, no switch, cubic spline,
# NNGB 50 in 3-D / 20 in 2-D).  The KH tests need a viscosity switch (without it
# alpha = 1 damps the shear layer: McNally n = 128 gives M(1.5) = 0.002 instead of
# 0.148) and a smoother kernel sum than NNGB 20 in 2-D (noise).
KH_OPTIONS_2D = dict(switch="balsara", kernel="wendland2", nngb=60)
KH_OPTIONS_3D = dict(switch="balsara")


def default_options(test, dimension):
    """run.Options of pair disph for a test ('sod', 'kh', 'mcnally', 'square')."""
    if test in ("kh", "mcnally"):
        return run.Options(**(KH_OPTIONS_2D if dimension == 2 else KH_OPTIONS_3D))
    return run.Options()


def _options(scheme, options, test=None, dimension=3):
    """run.Options of a run: ``options`` is None (the test's default), a
    run.Options (used as it is), or a dict of run.Options fields that override
    the test's default (e.g. {"switch": "balsara"})."""
    if isinstance(options, dict):
        return dataclasses.replace(default_options(test, dimension), **options)
    return options or default_options(test, dimension)


def describe_options(scheme, options, dimension):
    """Short text of the scheme parameters of a run."""
    nngb = options.nngb if options.nngb is not None else sph.default_nngb(dimension)
    if scheme == "sph/idealgas":
        return f"Lucy kernel, ~{nngb:g} ngb, nu={options.idealgas_alpha:g}, fixed dt = cfl H_min/(3 c_max)"
    alpha, beta = options.viscosity
    text = f"{options.kernel}/{nngb:g} ngb, alpha={alpha:g} beta={beta:g}, switch {options.switch}"
    return text + (f", {options.extra_pair}" if options.extra_pair else "")


class RunFailed(Exception):
    """A LAMMPS run of the validation stopped with an error."""


def _run(scene, scheme, times, workdir, nprocs, options, log=print, cache=None):
    start = time.perf_counter()
    try:
        res = run.run(scene, scheme, times, workdir, nprocs=nprocs, options=options, cache=cache)
    except Exception as exc:  # run.LammpsError, or an error of the Python side
        text = " ".join(str(exc).split())
        log(f"    {scheme:13s} N={scene.n:7d} FAILED after {time.perf_counter() - start:.1f} s: {text}")
        raise RunFailed(f"run failed: {text} (see {workdir}/log.lammps)") from exc
    log(f"    {scheme:13s} N={scene.n:7d} steps={res.steps:6d} wall={res.wall:7.1f} s "
        f"({1e6 * res.wall / max(1, res.steps * scene.n):.2f} us/particle-step)"
        f" total {time.perf_counter() - start:.1f} s")
    return res


def _not_applicable_record(cls, variant, scene, scheme, n):
    """sph/idealgas in a gamma = 5/3 test: a row that says why it did not run."""
    return cls(**_run_fields(cls, variant, scene, scheme, n), not_applicable=NOT_APPLICABLE)


def _failed_record(cls, variant, scene, scheme, n, options, error):
    return cls(**_run_fields(cls, variant, scene, scheme, n),
               options=describe_options(scheme, options, scene.dimension), failed=str(error))


def _prune_dumps(res, keep):
    """Delete the dump files of a run that hold no snapshot a figure needs
    (``keep``: indices into res.snapshots)."""
    needed = {res.snapshots[i]["file"] for i in keep}
    for name in os.listdir(res.workdir):
        if name.startswith("dump.") and name not in needed:
            os.remove(os.path.join(res.workdir, name))


def _run_fields(cls, variant, scene, scheme, n, res=None, options=None):
    """The fields of a :class:`sphdi.records.Validation` that say what was run
    (and, with the run's result ``res``, its steps, wall time and energy error)."""
    fields = dict(test=cls.KIND, variant=variant, scheme=scheme, n=n, N=int(scene.n), dimension=scene.dimension,
                  gamma=float(scene.gamma), lattice=scene.meta.get("lattice_kind"))
    if options is not None and res is not None:
        fields["options"] = describe_options(scheme, options, scene.dimension)
    if res is not None:
        fields.update(wall=float(res.wall), steps=int(res.steps), energy_error=analysis.energy_change(res.thermo),
                      workdir=str(res.workdir))
    return fields


# ---------------------------------------------------------------------------
# Sod shock tube
# ---------------------------------------------------------------------------


def sod(ns=SOD_N, schemes=SCHEMES, out="out/validation", nprocs=1, t=0.2, dimension=3,
        lattice_kind="glass", options=None, cross_section_cells=6, log=print, keep_snapshots=True, jitter=0.0,
        cache=None):
    """Run the Sod tube at every resolution ``ns`` (n_left, particles per unit
    length in the dense state) with every scheme; returns the records."""
    records = []
    for n in ns:
        scene = scenes.sod(n_left=n, dimension=dimension, lattice_kind=lattice_kind,
                           cross_section_cells=cross_section_cells, jitter=jitter)
        log(f"  sod {dimension}-D n_left={n}: {scene.n} particles, gamma={scene.gamma}")
        for scheme in schemes:
            opts = _options(scheme, options, "sod", dimension)
            workdir = os.path.join(out, "runs", f"sod{dimension}d_n{n}_{_slug(scheme)}")
            note = None
            try:
                try:
                    res = _run(scene, scheme, [t], workdir, nprocs, opts, log, cache)
                except RunFailed as first:
                    if scheme != "sph/idealgas":
                        raise
                    # sph/idealgas has a fixed dt (run.py: cfl * H_min / (3 c_max)); halve it once
                    note = f"cfl {opts.cfl:g} blew up ({first}); rerun with cfl {opts.cfl / 2:g}"
                    opts = dataclasses.replace(opts, cfl=opts.cfl / 2)
                    res = _run(scene, scheme, [t], workdir, nprocs, opts, log, cache)
            except RunFailed as err:
                records.append(_failed_record(Sod, f"{dimension}d", scene, scheme, n, opts, err))
                continue
            fields = _run_fields(Sod, f"{dimension}d", scene, scheme, n, res, opts)
            if note:
                fields["options"] += f", cfl {opts.cfl:g} (dt halved: cfl {2 * opts.cfl:g} went unstable)"
            # the snapshot's own time: a fixed-step sph/idealgas run dumps the first step past t
            t_snap = res.snapshots[-1]["time"]
            rec = Sod(**fields, note=note, t=t_snap,
                      **analysis.sod_metrics(scene, res.snapshots[-1], t_snap, opts.nngb))
            if keep_snapshots:
                rec.scene, rec.snapshot = scene, res.snapshots[-1]
            records.append(rec)
    return records


# the 3-D Sod tube from a perfect lattice, a jittered one and a glass: (lattice kind, jitter)
SOD_STARTS = {"lattice": ("cubic", 0.0), "jittered lattice": ("cubic", 0.05), "glass": ("glass", 0.0)}
SOD_STARTS_N = (32, 64)
STARTS_BEGIN = "<!-- begin: written by python -m sphdi starts --publish -->"
STARTS_END = "<!-- end: written by python -m sphdi starts -->"


def sod_starts(ns=SOD_STARTS_N, schemes=("disph", "ssph"), out="out/starts", nprocs=1, log=print):
    """The 3-D Sod tube at each n_left of ``ns`` from each start of :data:`SOD_STARTS`
    (two simple cubic lattices at a spacing ratio of 2; the same with every
    coordinate displaced by a uniform random 5% of the mean spacing, as
    ``displace_atoms random``; glass tiles) with every scheme; returns the records."""
    records = []
    for start, (kind, jitter) in SOD_STARTS.items():
        log(f"{start}:")
        for rec in sod(ns, schemes, os.path.join(out, start.replace(" ", "_")), nprocs, lattice_kind=kind,
                       jitter=jitter, log=log, keep_snapshots=False):
            rec.start = start
            records.append(rec)
    return records


# ---------------------------------------------------------------------------
# Kelvin-Helmholtz (the sharp 4:1 setup and McNally et al. 2012)
# ---------------------------------------------------------------------------


def _kh_scene(variant, n, lattice_kind):
    if variant == "2d":
        return scenes.kelvin_helmholtz("seed", n=n, dimension=2, lattice_kind=lattice_kind)
    if variant == "slab":
        return scenes.kelvin_helmholtz("seed", n=n, dimension=3, slab_thickness=scenes.KH_SLAB_THICKNESS,
                                       lattice_kind=lattice_kind)
    if variant == "cube":
        return scenes.kelvin_helmholtz("seed", n=n, dimension=3, lattice_kind=lattice_kind)
    if variant == "smooth":
        # equal-mass rows (McNally's builder has no glass); the rho 4 | 1
        return scenes.kelvin_helmholtz("mcnally", n=n, density_ratio=4.0)
    raise ValueError(f"unknown KH variant {variant!r} (2d, slab, cube, smooth)")


def kh(variants=None, schemes=("disph", "ssph"), out="out/validation", nprocs=1, t_end_tau=3.0,
       every_tau=0.1, lattice_kind="glass", options=None, log=print, cache=None):
    """The sharp 4:1 KH test: ``variants`` = {variant: resolutions}, variant '2d',
    'slab' (3-D, thickness scenes.KH_SLAB_THICKNESS), 'cube' or 'smooth' (2-D, McNally's smoothed
    interfaces at the 4:1 contrast, equal-mass rows); n = particles per unit
    length in the rho = 1 layer.  Runs to ``t_end_tau`` tau_KH with a snapshot
    every ``every_tau`` tau_KH; records M(t) and M at 1, 2, 3 tau_KH."""
    variants = variants or {"2d": KH_2D_N, "slab": KH_SLAB_N, "cube": KH_CUBE_N, "smooth": KH_SMOOTH_N}
    records = []
    for variant, ns in variants.items():
        for n in ns:
            scene = _kh_scene(variant, n, lattice_kind)
            tau = scene.meta["tau_kh"]
            k_steps = int(round(t_end_tau / every_tau))
            times = [tau * every_tau * k for k in range(1, k_steps + 1)]
            log(f"  kh 4:1 {variant} n={n}: {scene.n} particles, tau_KH={tau:.4g}, t_end={times[-1]:.4g}")
            for scheme in schemes:
                if scheme == "sph/idealgas":
                    records.append(_not_applicable_record(KH, variant, scene, scheme, n))
                    continue
                opts = _options(scheme, options, "kh", scene.dimension)
                try:
                    res = _run(scene, scheme, times, os.path.join(out, "runs", f"kh_{variant}_n{n}_{_slug(scheme)}"),
                               nprocs, opts, log, cache)
                except RunFailed as err:
                    records.append(_failed_record(KH, variant, scene, scheme, n, opts, err))
                    continue
                M = analysis.kh_amplitudes(scene, res.snapshots)
                tt = np.array([0.0] + times)
                at_tau = {}
                for k in (1, 2, 3):
                    if k * tau <= tt[-1] + 1e-9:
                        at_tau[f"M_{k}tau"] = float(np.interp(k * tau, tt, M))
                        at_tau[f"growth_{k}tau"] = at_tau[f"M_{k}tau"] / float(M[0])
                rec = KH(**_run_fields(KH, variant, scene, scheme, n, res, opts), tau_kh=tau, t=tt.tolist(),
                         M=M.tolist(), M0=float(M[0]), growth_rate_linear=2.0 * np.pi / tau,
                         growth_rate_measured=analysis.growth_rate(tt, M, 0.25 * tau), **at_tau)
                keep = {int(np.argmin(np.abs(tt - k * tau))): k for k in range(0, 4) if k * tau <= tt[-1] + 1e-9}
                rec.scene = scene
                rec.maps = {k: res.snapshots[i] for i, k in keep.items()}
                _prune_dumps(res, keep)
                records.append(rec)
    return records


def mcnally(ns=MCNALLY_N, schemes=("disph", "ssph"), out="out/validation", nprocs=1, t_end=1.5, every=0.05,
            lattice_kind="cubic", options=None, log=print, largest_schemes=None, cache=None):
    """McNally, Lyra & Passy (2012) KH test in 2-D; n = particles per unit length
    in the rho = 1 layer (equal-mass rows, ``lattice_kind`` 'cubic' or 'hex'; the
    builder has no glass).  Records M(t) and the deviation from the reference
    max |M / M_ref - 1| over 0.5 <= t <= 1.5."""
    t_ref, M_ref = analysis.load_mcnally_reference(mcnally_reference_path())
    records = []
    times = [every * k for k in range(1, int(round(t_end / every)) + 1)]
    for n in ns:
        scene = scenes.kelvin_helmholtz("mcnally", n=n, lattice_kind=lattice_kind)
        log(f"  kh mcnally n={n}: {scene.n} particles, t_end={times[-1]:.4g}")
        for scheme in schemes:
            if largest_schemes is not None and n == max(ns) and len(ns) > 1 and scheme not in largest_schemes:
                continue
            if scheme == "sph/idealgas":
                records.append(_not_applicable_record(McNally, "2d", scene, scheme, n))
                continue
            opts = _options(scheme, options, "mcnally", 2)
            try:
                res = _run(scene, scheme, times, os.path.join(out, "runs", f"mcnally_n{n}_{_slug(scheme)}"),
                           nprocs, opts, log, cache)
            except RunFailed as err:
                records.append(_failed_record(McNally, "2d", scene, scheme, n, opts, err))
                continue
            M = analysis.kh_amplitudes(scene, res.snapshots)
            tt = np.array([0.0] + times)
            rec = McNally(**_run_fields(McNally, "2d", scene, scheme, n, res, opts), t=tt.tolist(), M=M.tolist(),
                          M0=float(M[0]), deviation=analysis.mcnally_deviation(tt, M, t_ref, M_ref, 0.5, 1.5),
                          deviation_t1=float(abs(np.interp(1.0, tt, M) / np.interp(1.0, t_ref, M_ref) - 1.0)),
                          M_1_5=float(np.interp(1.5, tt, M)), M_ref_1_5=float(np.interp(1.5, t_ref, M_ref)))
            keep = {int(np.argmin(np.abs(tt - t))): t for t in (0.0, 0.5, 1.0, 1.5) if t <= tt[-1] + 1e-9}
            rec.scene = scene
            rec.maps = {t: res.snapshots[i] for i, t in keep.items()}
            _prune_dumps(res, keep)
            records.append(rec)
    return records


# ---------------------------------------------------------------------------
# Hydrostatic square
# ---------------------------------------------------------------------------


def square(variants=None, schemes=("disph", "ssph"), out="out/validation", nprocs=1, times=(1.0, 2.0, 4.0),
           lattice_kind="glass", options=None, corner=0.05, log=print, cache=None):
    """Hydrostatic square: ``variants`` = {'2d' | '3d': resolutions} (n =
    particles per unit length outside); metrics at ``times``."""
    variants = variants or {"2d": SQUARE_2D_N, "3d": SQUARE_3D_N}
    records = []
    for variant, ns in variants.items():
        dim = 2 if variant == "2d" else 3
        for n in ns:
            scene = scenes.square(n=n, dimension=dim, lattice_kind=lattice_kind)
            log(f"  square {variant} n={n}: {scene.n} particles")
            for scheme in schemes:
                if scheme == "sph/idealgas":
                    records.append(_not_applicable_record(Square, variant, scene, scheme, n))
                    continue
                opts = _options(scheme, options, "square", dim)
                try:
                    res = _run(scene, scheme, list(times),
                               os.path.join(out, "runs", f"square_{variant}_n{n}_{_slug(scheme)}"), nprocs, opts, log,
                               cache)
                except RunFailed as err:
                    records.append(_failed_record(Square, variant, scene, scheme, n, opts, err))
                    continue
                states = [SquareState(**analysis.square_metrics_nd(scene, res.snapshots[0], snap, corner))
                          for snap in res.snapshots[1:]]
                rec = Square(**_run_fields(Square, variant, scene, scheme, n, res, opts), times=list(times),
                             states=states)
                rec.scene = scene
                rec.maps = dict(zip([0.0] + list(times), res.snapshots))
                records.append(rec)
    return records


def save_records(records, path):
    """The records (:mod:`sphdi.records`) as JSON."""
    save_file(path, records)


def load_records(path):
    """The records of a file written by :func:`save_records`."""
    return load_file(path)[0]


# ---------------------------------------------------------------------------
# The qualitative claims for DISPH (doc/theory.md, section 8), evaluated on records
# ---------------------------------------------------------------------------

CLAIM_BLIP_RATIO = 3.0        # SSPH's contact blip / DISPH's
CLAIM_KH_RATIO = 2.0          # DISPH's M(2 tau)/M(0) over SSPH's, sharp 4:1 KH in 2-D
CLAIM_CORNER_DISPH = 0.5      # corner retention at t = 2 under DISPH, at least
CLAIM_CORNER_RATIO = 3.0      # ... and at least this factor lower under SSPH
MCNALLY_TARGET = 0.20         # max |M/M_ref - 1| for 0.5 <= t <= 1.5 (DISPH, largest n)


@dataclasses.dataclass(frozen=True)
class Claim:
    """A claim for DISPH on the records of one test (and variant), per resolution
    (``largest``: at the largest only): DISPH's record ``d`` against that of the
    scheme ``against`` (``s``; None: DISPH alone), where ``needs(d)``;
    ``holds(d, s)`` and ``numbers(d, s)``, the text of the table."""
    text: str
    test: str
    variant: str
    holds: object
    numbers: object
    against: str = "ssph"
    needs: object = lambda d: True
    largest: bool = False


def _corners(r):
    return r.at(2.0).corner_retention


CLAIMS = (
    Claim("Sod: DISPH contact blip >= 3x smaller than SSPH's", "sod", None,
          holds=lambda d, s: s.blip >= CLAIM_BLIP_RATIO * d.blip,
          numbers=lambda d, s: f"blip DISPH {d.blip:.3f}, SSPH {s.blip:.3f} (ratio {s.blip / d.blip:.1f})"),
    Claim("KH 4:1 2-D: DISPH M(2 tau)/M(0) >= 2x SSPH's", "kh", "2d", needs=lambda d: d.growth_2tau is not None,
          holds=lambda d, s: d.growth_2tau >= CLAIM_KH_RATIO * s.growth_2tau,
          numbers=lambda d, s: f"M(2tau)/M(0) DISPH {d.growth_2tau:.2f}, SSPH {s.growth_2tau:.2f} "
                               f"(ratio {d.growth_2tau / s.growth_2tau:.1f})"),
) + tuple(
    Claim(f"square {variant}: corner retention at t=2 >= 0.5 (DISPH), >= 3x lower (SSPH)", "square", variant,
          needs=lambda d: 2.0 in d.times,
          holds=lambda d, s: _corners(d) >= CLAIM_CORNER_DISPH and _corners(s) * CLAIM_CORNER_RATIO <= _corners(d),
          numbers=lambda d, s: f"DISPH {_corners(d):.2f}, SSPH {_corners(s):.2f}")
    for variant in ("2d", "3d")
) + (
    Claim("McNally KH: DISPH within 20% of the reference for 0.5 <= t <= 1.5 (target)", "mcnally", None,
          against=None, largest=True, holds=lambda d, s: d.deviation <= MCNALLY_TARGET,
          numbers=lambda d, s: f"max deviation {100 * d.deviation:.0f}% at N = {d.N}"),
)


def _pairs(records, test, variant=None):
    """{n: {scheme: record}} of the runs of one test (and variant) that measured."""
    out = {}
    for r in records:
        if r.test == test and (variant is None or r.variant == variant) and r.measured:
            out.setdefault(r.n, {})[r.scheme] = r
    return out


def claims(records):
    """The claims of :data:`CLAIMS` per resolution: list of (claim, n, holds, numbers)."""
    out = []
    for claim in CLAIMS:
        by_n = _pairs(records, claim.test, claim.variant)
        for n in sorted(by_n)[-1:] if claim.largest else sorted(by_n):
            d, s = by_n[n].get("disph"), by_n[n].get(claim.against)
            if d is None or (claim.against and s is None) or not claim.needs(d):
                continue
            out.append((claim.text, n, claim.holds(d, s), claim.numbers(d, s)))
    return out


# ---------------------------------------------------------------------------
# Drivers: validate and demo
# ---------------------------------------------------------------------------

TESTS = ("sod", "kh", "mcnally", "square")


def _figures(records, out, log=print):
    """All figures of the records into ``out``; returns {caption: file name}."""
    from . import plots

    figs = {}
    sod_recs = [r for r in records if r.test == "sod"]
    for n in sorted({r.n for r in sod_recs}):
        name = f"sod_profiles_n{n}.png"
        plots.sod_profiles([r for r in sod_recs if r.n == n], os.path.join(out, name))
        figs[f"Sod profiles, n_left = {n}"] = name
    if len({r.n for r in sod_recs}) > 1:
        plots.sod_convergence(sod_recs, tables.convergence_orders(records), os.path.join(out, "sod_convergence.png"))
        figs["Sod L1 convergence"] = "sod_convergence.png"

    def maps(prefix, caption, title, rs, **options):
        """The density maps of the runs ``rs`` at their largest resolution (``title``
        with its n and N)."""
        if not rs:
            return
        n = max(r.n for r in rs)
        top = [r for r in rs if r.n == n]
        name = f"{prefix}_n{n}_maps.png"
        plots.density_maps(top, os.path.join(out, name), title.format(n=n, N=top[0].N), **options)
        figs[caption] = name

    kh_recs = [r for r in records if r.test == "kh" and r.measured]
    for variant in ("2d", "slab", "cube", "smooth"):
        maps(f"kh_{variant}", f"KH {variant} density maps",
             f"KH sharp 4:1 setup, {variant}, n = {{n}} ({{N}} particles), gamma = 5/3",
             [r for r in kh_recs if r.variant == variant], vmin=1.0, vmax=4.0, time_label=lambda k: f"t = {k} tau_KH")
    if kh_recs:
        plots.kh_amplitude(kh_recs, os.path.join(out, "kh_amplitude.png"),
                           "KH sharp 4:1 setup: mode amplitude (rho 4 | 1, shear +-0.5, gamma 5/3)")
        figs["KH mode amplitude"] = "kh_amplitude.png"
    mc = [r for r in records if r.test == "mcnally" and r.measured]
    if mc:
        t_ref, M_ref = analysis.load_mcnally_reference(mcnally_reference_path())
        plots.mcnally_amplitude(mc, t_ref, M_ref, os.path.join(out, "mcnally_amplitude.png"))
        figs["McNally KH mode amplitude"] = "mcnally_amplitude.png"
        maps("mcnally", "McNally KH density maps", "KH McNally et al. (2012), n = {n} ({N} particles)", mc,
             vmin=1.0, vmax=2.0)
    sq = [r for r in records if r.test == "square" and r.maps is not None]
    for variant in ("2d", "3d"):
        maps(f"square_{variant}", f"square {variant} density maps",
             f"Hydrostatic square, {variant}, n = {{n}} ({{N}} particles), gamma = 5/3",
             [r for r in sq if r.variant == variant], vmin=1.0, vmax=4.0)
    log(f"  figures: {', '.join(figs.values())}")
    return figs


def _setup_text(records):
    return ("Every scheme of a test and resolution starts from the same particles (glass = periodic glass "
            "tiles relaxed with pair disph, sphdi.scenes.glass; the McNally builder places equal-mass rows on a "
            "lattice). pair disph runs use fix disph/dt with CFL 0.3 and the TC92 gradient for the cubic spline; "
            "sph/idealgas (with sph/rhosum) has a cutoff per type pair for ~NNGB neighbors and a fixed dt. "
            "Wall times are of one MPI rank on a 2-core machine shared with other jobs (indicative only). "
            "Energy error = (E_end - E_0)/E_0 of E = KE + sum m u.")


def _report_body(records, figs, extra, figure_dir=""):
    """The generated part of a report: setup, tables, claims, figures (links into
    ``figure_dir``)."""
    text = [_setup_text(records), "", tables.markdown_tables(records)]
    if claims(records):
        text += ["### The claims", "", tables.claims_table(claims(records)), ""]
    if extra:
        text += [extra, ""]
    if figs:
        text += ["### Figures", ""] + [f"![{cap}]({figure_dir}{name})" for cap, name in figs.items()] + [""]
    return "\n".join(text)


def write_report(records, out, title, figs=None, extra=""):
    """validation.md (tables, claims, figures) and results.json into ``out``."""
    figs = figs if figs is not None else {}
    Path(out).mkdir(parents=True, exist_ok=True)
    path = os.path.join(out, "validation.md")
    with open(path, "w") as fh:
        fh.write(f"# {title}\n\n" + _report_body(records, figs, extra))
    save_records(records, os.path.join(out, "results.json"))
    return path


PUBLISH_BEGIN = "<!-- begin: written by make validate (python -m sphdi validate all --publish) -->"
PUBLISH_END = "<!-- end: written by make validate -->"


def publish(records, out, figs, extra, doc):
    """Put the generated tables and figures into the document ``doc`` (between
    the PUBLISH_BEGIN/PUBLISH_END lines, the rest of it is prose) and copy the
    figures from ``out`` to ``figures/validation/`` beside it, so the committed
    page shows what the last make validate measured."""
    figure_dir = Path(doc).parent / "figures" / "validation"
    figure_dir.mkdir(parents=True, exist_ok=True)
    for stale in figure_dir.glob("*.png"):
        if stale.name not in figs.values():
            stale.unlink()
    for name in figs.values():
        shutil.copyfile(os.path.join(out, name), figure_dir / name)
    docs.fill_block(doc, PUBLISH_BEGIN, PUBLISH_END,
                    _report_body(records, figs, extra, figure_dir="figures/validation/"))


def run_validation(which="all", ns=None, out="out/validation", nprocs=1, lattice_kind="glass", options=None,
                   log=print, publish_to=None, cache=None):
    """Run the selected tests ('sod', 'kh', 'mcnally', 'square' or 'all'),
    write the figures, validation.md and results.json into ``out``; returns the
    records.  ``ns`` overrides the resolutions of every selected test (all
    variants).  ``publish_to``: a document to fill with the tables and figures
    (:func:`publish`).  ``cache``: a :class:`sphdi.run.RunCache` of finished
    runs to read back instead of rerunning."""
    tests = TESTS if which == "all" else (which,)
    Path(out).mkdir(parents=True, exist_ok=True)
    records = []
    start = time.perf_counter()
    for test in tests:
        log(f"{test}:")
        t0 = time.perf_counter()
        if test == "sod":
            records += sod(ns or SOD_N, out=out, nprocs=nprocs, lattice_kind=lattice_kind, options=options, log=log,
                           cache=cache)
        elif test == "kh":
            variants = {v: (ns or d) for v, d in (("2d", KH_2D_N), ("slab", KH_SLAB_N), ("cube", KH_CUBE_N),
                                                  ("smooth", KH_SMOOTH_N))}
            records += kh(variants, schemes=SCHEMES, out=out, nprocs=nprocs, lattice_kind=lattice_kind,
                          options=options, log=log, cache=cache)
        elif test == "mcnally":
            records += mcnally(ns or MCNALLY_N, schemes=SCHEMES, out=out, nprocs=nprocs, options=options, log=log,
                               largest_schemes=MCNALLY_LARGEST_SCHEMES + ("sph/idealgas",), cache=cache)
        elif test == "square":
            variants = {"2d": ns or SQUARE_2D_N, "3d": ns or SQUARE_3D_N}
            records += square(variants, schemes=SCHEMES, out=out, nprocs=nprocs, lattice_kind=lattice_kind,
                              options=options, log=log, cache=cache)
        else:
            raise ValueError(f"unknown test {test!r}; expected one of {TESTS} or 'all'")
        log(f"  {test} done in {time.perf_counter() - t0:.0f} s")
        save_records(records, os.path.join(out, "results.json"))
    figs = _figures(records, out, log)
    elapsed = time.perf_counter() - start
    extra = f"Total wall time of this validation: {elapsed / 60:.1f} min."
    path = write_report(records, out, "SPH-DI validation: the three standard tests", figs, extra=extra)
    log(f"wrote {path} ({elapsed / 60:.1f} min)")
    if publish_to:
        publish(records, out, figs, extra, publish_to)
        log(f"published the tables and {len(figs)} figures into {publish_to}")
    return records


def demo(out="out/demo", n=DEMO_SOD_N, nprocs=1, lattice_kind="glass", options=None, log=print):
    """The main demonstration: the 3-D Sod tube with disph, ssph and
    sph/idealgas side by side on the same glass; profile figure and table."""
    from . import plots

    start = time.perf_counter()
    Path(out).mkdir(parents=True, exist_ok=True)
    log(f"SPH-DI demo: 3-D Sod shock tube, n_left = {n}, gamma = 1.4, t = 0.2, schemes {', '.join(SCHEMES)}")
    records = sod([n], out=out, nprocs=nprocs, lattice_kind=lattice_kind, options=options, log=log)
    plots.sod_profiles(records, os.path.join(out, "sod_profiles.png"))
    table = tables.sod_table(records)
    elapsed = time.perf_counter() - start
    write_report(records, out, "SPH-DI demo: 3-D Sod shock tube", {"Sod profiles": "sod_profiles.png"},
                 extra=f"Total wall time of the demo: {elapsed:.0f} s.")
    log("")
    log(table)
    log("")
    log(tables.claims_table(claims(records)))
    log(f"\nwrote {os.path.join(out, 'sod_profiles.png')} and {os.path.join(out, 'validation.md')} "
        f"({elapsed:.0f} s)")
    return records
