"""The records of the two campaigns: one small dataclass per kind of case, with
what was run and what was measured, and their JSON files.

- :class:`Envelope` and its kinds (:class:`Sedov`, :class:`Noh`, ...): a case of
  the stability envelope (:mod:`sphdi.extremes`, doc/stability.md).  Every
  measured field carries the name the page's table prints (:func:`measured`);
  :meth:`Envelope.numbers` lists them in the table's order.
- :class:`Validation` and its kinds (:class:`Sod`, :class:`KH`, :class:`McNally`,
  :class:`Square`): a run of the standard tests (:mod:`sphdi.validate`,
  doc/validation.md); the measured fields are those of the metrics of
  :mod:`sphdi.analysis` (``Sod(**analysis.sod_metrics(...))``).

:func:`save` writes records as JSON (each with its ``kind``), :func:`load` reads
them back into the same classes; fields marked :func:`transient` (scenes,
snapshots a figure needs) stay in memory only.
"""
import dataclasses
import json
import os
from typing import ClassVar

KINDS = {}
# the schemes of the standard tests, in the order of their tables
SCHEMES = ("disph", "ssph", "sph/idealgas")


def kind(cls):
    """Register a record class under its ``KIND`` for :func:`load`."""
    KINDS[cls.KIND] = cls
    return cls


def measured(label):
    """A measured field and the name the table prints for it (a format string
    over the record's fields: ``"blip t={t_end:g}"``); None = not measured."""
    return dataclasses.field(default=None, metadata={"label": label})


def transient():
    """A field kept in memory only (scenes, snapshots): not written by :func:`save`."""
    return dataclasses.field(default=None, repr=False, compare=False, metadata={"transient": True})


def as_dict(record):
    """The JSON form of a record: its kind and every field that is not transient
    (a list of records, such as the states of :class:`Square`, as their JSON forms)."""
    out = {"kind": record.KIND}
    for f in dataclasses.fields(record):
        if not f.metadata.get("transient"):
            value = getattr(record, f.name)
            if isinstance(value, list):
                value = [as_dict(v) if dataclasses.is_dataclass(v) else v for v in value]
            out[f.name] = value
    return out


def from_dict(data):
    """The record of :func:`as_dict`'s ``data``."""
    data = {k: [from_dict(v) if isinstance(v, dict) and "kind" in v else v for v in value]
            if isinstance(value, list) else value for k, value in data.items()}
    return KINDS[data.pop("kind")](**data)


def _json_value(value):
    """numpy scalars as Python numbers."""
    return value.item() if hasattr(value, "item") else float(value)


def save(path, records, **extra):
    """Write ``records`` (and the ``extra`` entries of the file) to ``path``."""
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    with open(path, "w") as fh:
        json.dump({**extra, "records": [as_dict(r) for r in records]}, fh, indent=1, default=_json_value)


def load(path):
    """(records, the other entries) of a file written by :func:`save`."""
    with open(path) as fh:
        saved = json.load(fh)
    return [from_dict(r) for r in saved.pop("records")], saved


# ---------------------------------------------------------------------------
# The stability envelope (sphdi.extremes)
# ---------------------------------------------------------------------------


@dataclasses.dataclass(kw_only=True)
class Envelope:
    """One case of the envelope, a row of doc/stability.md: what was run (``test``,
    ``scheme``, ``param`` as the row says it, N particles, steps, wall time) and
    how it ended: ``outcome`` "accurate", "stable" (finite but outside the
    tolerance) or "failed" (LAMMPS stopped), ``why`` the reason, ``error`` the
    ERROR line of a failed run, ``warnings`` the distinct WARNING lines of its log.
    The measured fields are those of the kind (None where not measured: a failed
    run measures little)."""
    KIND: ClassVar[str] = "envelope"
    test: str
    scheme: str
    param: str
    N: int
    outcome: str = "accurate"
    why: str = ""
    wall: float = 0.0
    steps: int = 0
    error: str = None
    warnings: list = dataclasses.field(default_factory=list)

    def numbers(self):
        """{the name the table prints: value} of the measured fields, in the table's order."""
        values = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        return {f.metadata["label"].format(**values): values[f.name] for f in dataclasses.fields(self)
                if "label" in f.metadata and values[f.name] is not None}


@kind
@dataclasses.dataclass(kw_only=True)
class Sedov(Envelope):
    KIND: ClassVar[str] = "sedov"
    radius_error: float = measured("R_sim/R-1")
    radius_error_smoothed: float = measured("R_sim/R_smooth-1")
    estimator_bias: float = measured("R_smooth/R-1")
    radius_error_mass: float = measured("R_mass/R-1")
    l1_rho: float = measured("L1(rho)")
    l1_rho_smoothed: float = measured("L1(rho) vs smoothed")
    peak_rho: float = measured("peak rho/rho2")
    internal_rho_max: float = measured("max internal rho/rho2")
    conditioning: float = measured("max 1/(n dV)")
    conditioning_t0: float = measured("max 1/(n dV) t=0")
    energy_error: float = measured("dE/E")


@kind
@dataclasses.dataclass(kw_only=True)
class Noh(Envelope):
    KIND: ClassVar[str] = "noh"
    post_rho_error: float = measured("post-shock rho/rho_post-1")
    centre_rho_error: float = measured("centre rho err")
    centre_u_error: float = measured("centre u err (wall heating)")
    pre_rho_error: float = measured("pre-shock rho err")
    pre_u: float = measured("pre-shock u")
    conditioning: float = measured("max 1/(n dV)")
    energy_error: float = measured("dE/E")


@kind
@dataclasses.dataclass(kw_only=True)
class Contact(Envelope):
    KIND: ClassVar[str] = "contact"
    t_end: float = 1.0
    blip0: float = measured("blip t=0")
    blip_end: float = measured("blip t={t_end:g}")
    corner_retention: float = measured("corner retention")
    inside_fraction: float = measured("inside fraction")
    v_rms: float = measured("v_rms/c_out")
    conditioning: float = measured("max 1/(n dV)")
    dt_first: float = measured("dt (first)")
    dt_min: float = measured("dt (min)")


@kind
@dataclasses.dataclass(kw_only=True)
class Vacuum(Envelope):
    KIND: ClassVar[str] = "vacuum"
    front: float = measured("r_out/bound")
    energy_error: float = measured("dE/E")
    edge_rho0: float = measured("edge rho/rho_true t=0")
    edge_p0: float = measured("edge P/P0 t=0")
    p_min: float = measured("min P/P0")
    rho_kernel_max: float = measured("max rho/rho_kernel")
    rho_kernel_min: float = measured("min rho/rho_kernel")
    conditioning: float = measured("max 1/(n dV)")
    h_max: float = measured("h_max/h0")
    neighbors: float = measured("median neighbors")
    clamped_max: int = measured("clamped (max)")
    clamped_end: int = measured("clamped (end)")
    conditioning_run: float = measured("max 1/(n dV) (run)")


@kind
@dataclasses.dataclass(kw_only=True)
class Pairing(Envelope):
    KIND: ClassVar[str] = "pairing"
    paired: float = measured("paired (d_nn<0.5a)")
    paired0: float = measured("paired t=0")
    d_nn: float = measured("median d_nn/a")
    v_rms: float = measured("v_rms/c")
    energy_error: float = measured("dE/E")
    dt: float = measured("dt")


@kind
@dataclasses.dataclass(kw_only=True)
class Graded(Envelope):
    KIND: ClassVar[str] = "graded"
    h_ratio: float = measured("h_max/h_min")
    middle_rings: int = measured("middle rings")
    v_rms_middle: float = measured("v/c rms (middle)")
    p_error_middle: float = measured("|P-P0|/P0 median (middle)")
    energy_error: float = measured("dE/E")
    steps_run: int = measured("steps")


@kind
@dataclasses.dataclass(kw_only=True)
class LongRun(Envelope):
    KIND: ClassVar[str] = "long run"
    energy_error: float = measured("dE/E")
    drift: float = measured("drift (end)")
    v_rms: float = measured("v_rms/c")
    v_max: float = measured("v_max/c")
    rho_scatter: float = measured("rho scatter")
    crossings: float = measured("t_end (sound crossings)")


@kind
@dataclasses.dataclass(kw_only=True)
class TimeStep(Envelope):
    KIND: ClassVar[str] = "time step"
    dt_cfl: float = measured("dt_CFL")
    energy_error: float = measured("dE/E")
    l1_rho: float = measured("L1(rho)")


@kind
@dataclasses.dataclass(kw_only=True)
class Scale(Envelope):
    KIND: ClassVar[str] = "energy scale"
    v_rms: float = measured("v_rms/c")
    energy_error: float = measured("dE/E")
    dt: float = measured("dt c0")


# ---------------------------------------------------------------------------
# The standard tests (sphdi.validate)
# ---------------------------------------------------------------------------


@dataclasses.dataclass(kw_only=True)
class Validation:
    """One run of a standard test: the test and its ``variant`` ('3d', '2d',
    'slab', ...), the scheme, n (particles per unit length) and N, the scene's
    dimension, gamma and lattice, the scheme parameters (``options``, as the
    tables print them); its steps, wall time and energy error.  A run that did not
    happen says why: ``not_applicable`` (the scheme cannot represent the test) or
    ``failed`` (the LAMMPS error); ``note``: what was changed to make it run."""
    KIND: ClassVar[str] = "validation"
    test: str
    variant: str
    scheme: str
    n: int
    N: int
    dimension: int
    gamma: float
    lattice: str = None
    options: str = None
    wall: float = None
    steps: int = None
    energy_error: float = None
    workdir: str = None
    failed: str = None
    not_applicable: str = None
    note: str = None
    start: str = None        # the start of the Sod tube (sod_starts): lattice, jittered lattice, glass
    scene: object = transient()
    maps: dict = transient()  # {time: snapshot} of the density maps

    @property
    def measured(self):
        """False for a run that is not applicable or failed."""
        return self.failed is None and self.not_applicable is None


@kind
@dataclasses.dataclass(kw_only=True)
class Sod(Validation):
    """The Sod tube: the metrics of :func:`sphdi.analysis.sod_metrics` at the
    snapshot's time ``t``."""
    KIND: ClassVar[str] = "sod"
    t: float = None
    l1_rho: float = None
    l1_p: float = None
    l1_vx: float = None
    blip: float = None
    blip_halfwidth: float = None
    p_star: float = None
    x_contact: float = None
    rarefaction_plateau: float = None
    star_density: float = None
    rho_star: float = None
    contact_step: float = None
    snapshot: dict = transient()


@dataclasses.dataclass(kw_only=True)
class ModeAmplitude(Validation):
    """A Kelvin-Helmholtz test: the mode amplitude M at the times ``t``
    (:func:`sphdi.analysis.kh_amplitudes`), M0 = M(0)."""
    t: list = None
    M: list = None
    M0: float = None


@kind
@dataclasses.dataclass(kw_only=True)
class KH(ModeAmplitude):
    """The sharp 4:1 Kelvin-Helmholtz test: M(t), its growth rates and M(k tau)/M(0)
    (None past the end of the run)."""
    KIND: ClassVar[str] = "kh"
    tau_kh: float = None
    growth_rate_linear: float = None
    growth_rate_measured: float = None
    M_1tau: float = None
    M_2tau: float = None
    M_3tau: float = None
    growth_1tau: float = None
    growth_2tau: float = None
    growth_3tau: float = None


@kind
@dataclasses.dataclass(kw_only=True)
class McNally(ModeAmplitude):
    """The McNally et al. (2012) test: M(t) and its deviation from their reference
    (:func:`sphdi.analysis.mcnally_deviation`)."""
    KIND: ClassVar[str] = "mcnally"
    deviation: float = None
    deviation_t1: float = None
    M_1_5: float = None
    M_ref_1_5: float = None


@kind
@dataclasses.dataclass(kw_only=True)
class SquareState:
    """The metrics of :func:`sphdi.analysis.square_metrics_nd` at one time."""
    KIND: ClassVar[str] = "square state"
    inside_fraction: float
    corner_retention: float
    outer_intruders: int
    v_rms: float
    p_l1: float
    corner_particles: int


@kind
@dataclasses.dataclass(kw_only=True)
class Square(Validation):
    """The hydrostatic square: one :class:`SquareState` per time of ``times``."""
    KIND: ClassVar[str] = "square"
    times: list = None
    states: list = None

    def at(self, t):
        """The state at time ``t``."""
        return self.states[self.times.index(t)]
