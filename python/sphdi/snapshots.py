"""HDF5 snapshots in the SWIFT layout, and SWIFT/GADGET initial conditions.

Why a converter and not a dump style: LAMMPS plugins can add pair, fix,
compute, kspace, command, run and min styles, but not dump (nor atom) styles,
so a ``dump h5/swift`` would have to be compiled into LAMMPS itself, and the
PyPI wheel this package builds against has no HDF5.  The run therefore writes
ordinary text dumps (``dump custom``) and :func:`snapshot_from_dump` turns each
frame into a SWIFT snapshot with h5py.

Layout written by :func:`write_snapshot` (what swiftsimio and yt's SWIFT
frontend read; see doc/snapshots.md):

* ``Header``: BoxSize (3), NumPart_ThisFile / NumPart_Total /
  NumPart_Total_HighWord / MassTable / CanHaveTypes (7 entries, SWIFT's particle
  types), Dimension, Redshift, Scale-factor, Time (cosmic time in U_t),
  NumFilesPerSnapshot, Code = "SWIFT" (the layout marker yt looks for),
  OutputType = "FullVolume", RunName.
* ``Units`` and ``InternalCodeUnits``: U_M, U_L, U_t, U_I, U_T in CGS
  (:mod:`sphdi.units`).
* ``Cosmology``: H0 [internal units], h, Omega_m, Omega_b, Omega_cdm,
  Omega_lambda, Omega_k, Omega_r = 0 (no radiation: T_CMB_0 [K] = 0 there),
  w_0 = -1, w_a = 0, Redshift, Scale-factor, Cosmological run = 1.
* ``Policy`` (cosmological integration), ``Parameters`` (InitialConditions:periodic,
  Cosmology:*), ``HydroScheme`` (Adiabatic index, kernel), ``GravityScheme``,
  ``SubgridScheme``, ``Code``: metadata groups swiftsimio and yt read.
* ``PartType0`` (gas) and ``PartType1`` (dark matter): one dataset per field of
  :data:`FIELDS`, each with SWIFT's unit attributes (U_L/U_M/U_t/U_I/U_T exponent,
  a-scale exponent, h-scale exponent = 0, Conversion factor to CGS (not including
  cosmological corrections), Conversion factor to physical CGS (including
  cosmological corrections), Value stored as physical, Property can be converted
  to comoving, Expression for physical CGS units, Description).

Conventions of a :class:`Snapshot` in memory (those of the LAMMPS side, code
units): Coordinates comoving in [0, L); Velocities peculiar, a dx/dt (SWIFT's
convention, a-exponent 0); SmoothingLengths comoving in SWIFT's meaning (the
kernel support is kernel_gamma h, whereas LAMMPS' support is 2 h_LAMMPS);
Densities comoving (a^-3); InternalEnergies and Pressures physical.  The file
stores every field co-moving, as SWIFT does ("Value stored as physical" 0): u
and P are written as a^(3(gamma-1)) u and a^(3 gamma) P with a-exponents
-3(gamma-1) and -3 gamma, which swiftsimio and pynbody undo.
"""
import argparse
import datetime
import os
import sys
from dataclasses import dataclass, field

import h5py
import numpy as np

from . import cosmo_scenes, lammps_data, units
from .cosmology import Cosmology, physical_internal_energy
from .scenes import Scene

N_TYPES = 7  # SWIFT's particle types: gas, dark matter, DM background, sinks, stars, black holes, neutrinos
GAS, DARK_MATTER = 0, 1

# name: ((L, M, t) exponents, a-exponent as a function of gamma, physical in a Snapshot, description
# of the stored, co-moving values as SWIFT writes them)
FIELDS = {
    "Coordinates": ((1, 0, 0), lambda g: 1.0, False, "Co-moving positions of the particles"),
    "Velocities": ((1, 0, -1), lambda g: 0.0, False,
                   "Peculiar velocities of the particles, a dx/dt with x the co-moving positions"),
    "Masses": ((0, 1, 0), lambda g: 0.0, False, "Masses of the particles"),
    "ParticleIDs": ((0, 0, 0), lambda g: 0.0, False, "Unique IDs of the particles (LAMMPS atom IDs)"),
    "SmoothingLengths": ((1, 0, 0), lambda g: 1.0, False,
                         "Co-moving smoothing lengths h of the particles (kernel support kernel_gamma h)"),
    "InternalEnergies": ((2, 0, -2), lambda g: -3.0 * (g - 1.0), True,
                         "Co-moving thermal energies per unit mass of the particles"),
    "Densities": ((-3, 1, 0), lambda g: -3.0, False, "Co-moving mass densities of the particles"),
    "Pressures": ((-1, 1, -2), lambda g: -3.0 * g, True,
                  "Co-moving pressures of the particles, (gamma - 1) rho u"),
    # (L, M, t, T): the only field in kelvin; derived from u when written (write_snapshot)
    "Temperatures": ((0, 0, 0, 1), lambda g: 0.0, True,
                     "Temperatures of the gas, (gamma - 1) mu m_p u / k_B with the constant mean molecular "
                     "weight mu of HydroScheme (no ionisation model)"),
}
# mean molecular weight of the Temperatures (neutral primordial gas, that of the
# initial conditions of sphdi.cosmo_scenes)
DEFAULT_MU = 1.22

# kernel support / h in SWIFT's convention (Dehnen & Aly 2012, table 1, 3-D)
KERNEL_GAMMA = {"cubic": 1.825742, "wendland2": 1.936492, "wendland4": 2.207940}
_KERNEL_NAMES = {"cubic": "Cubic spline (M4)", "wendland2": "Wendland C2", "wendland4": "Wendland C4"}


@dataclass
class Snapshot:
    """Particles in code units (:mod:`sphdi.units`) with the conventions of the
    module doc; ``particles`` maps a SWIFT particle type (0 gas, 1 dark matter)
    to {dataset name: array}."""

    box: np.ndarray
    scale_factor: float
    time: float
    cosmology: Cosmology
    gamma: float = 5.0 / 3.0
    particles: dict = field(default_factory=dict)
    kernel: str = "cubic"
    run_name: str = "SPH-DI"
    mu: float = DEFAULT_MU

    @property
    def redshift(self):
        return 1.0 / self.scale_factor - 1.0


def _unit_attributes(name, gamma, a):
    exps, a_exp_of, _, description = FIELDS[name]
    el, em, et, etemp = (*exps, 0)[:4]
    a_exp = a_exp_of(gamma)
    cgs = units.cgs_factor(el, em, et, etemp)
    expression = " ".join(f"{u}^{e:g}" for u, e in (("cm", el), ("g", em), ("s", et), ("K", etemp)) if e) or "[ - ]"
    return {
        "U_L exponent": [float(el)], "U_M exponent": [float(em)], "U_t exponent": [float(et)],
        "U_I exponent": [0.0], "U_T exponent": [float(etemp)],
        "a-scale exponent": [a_exp], "h-scale exponent": [0.0],
        "Conversion factor to CGS (not including cosmological corrections)": [cgs],
        "Conversion factor to physical CGS (including cosmological corrections)": [cgs * a ** a_exp],
        "Value stored as physical": [0],
        "Property can be converted to comoving": [1],
        "Expression for physical CGS units": np.bytes_(expression),
        "Description": np.bytes_(description),
        "Is Compressed": False, "Lossy compression filter": np.bytes_("None"),
    }


def _units_attributes():
    return {"Unit mass in cgs (U_M)": [units.UNIT_MASS_CGS], "Unit length in cgs (U_L)": [units.UNIT_LENGTH_CGS],
            "Unit time in cgs (U_t)": [units.UNIT_TIME_CGS], "Unit current in cgs (U_I)": [units.UNIT_CURRENT_CGS],
            "Unit temperature in cgs (U_T)": [units.UNIT_TEMPERATURE_CGS]}


def write_snapshot(path, snap):
    """Write ``snap`` (a :class:`Snapshot`) as a SWIFT-layout HDF5 file."""
    c, a = snap.cosmology, float(snap.scale_factor)
    counts = np.zeros(N_TYPES, dtype=np.uint64)
    for ptype, fields in snap.particles.items():
        counts[ptype] = len(fields["ParticleIDs"])
    box = np.broadcast_to(np.asarray(snap.box, float), (3,)).copy()
    with h5py.File(path, "w") as f:
        header = f.create_group("Header")
        for key, value in {
            "BoxSize": box, "NumPart_ThisFile": counts, "NumPart_Total": counts,
            "NumPart_Total_HighWord": np.zeros(N_TYPES, dtype=np.uint64),
            "MassTable": np.zeros(N_TYPES), "InitialMassTable": np.zeros(N_TYPES),
            "CanHaveTypes": (counts > 0).astype(np.int32), "NumPartTypes": [N_TYPES],
            "Dimension": [3], "Redshift": [snap.redshift], "Scale-factor": [a], "Time": [float(snap.time)],
            "NumFilesPerSnapshot": [1], "ThisFile": [0], "Flag_Entropy_ICs": [0],
            "Code": np.bytes_("SWIFT"), "OutputType": np.bytes_("FullVolume"), "RunName": np.bytes_(snap.run_name),
            "Snapshot date": np.bytes_(datetime.datetime.now(datetime.timezone.utc).strftime("%H:%M:%S %Y-%m-%d %Z")),
        }.items():
            header.attrs[key] = value
        for group in ("Units", "InternalCodeUnits"):
            g = f.create_group(group)
            for key, value in _units_attributes().items():
                g.attrs[key] = value
        cosmo = f.create_group("Cosmology")
        for key, value in {
            "Cosmological run": [1], "H0 [internal units]": [c.H0], "h": [c.h], "Omega_m": [c.Omega_m],
            "Omega_b": [c.Omega_b], "Omega_cdm": [c.Omega_m - c.Omega_b], "Omega_lambda": [c.Omega_Lambda],
            "Omega_k": [c.Omega_k], "Omega_r": [0.0], "Omega_g": [0.0], "Omega_ur": [0.0], "Omega_nu_0": [0.0],
            "T_CMB_0 [K]": [0.0],
            "w_0": [-1.0], "w_a": [0.0], "w": [-1.0], "Redshift": [snap.redshift], "Scale-factor": [a],
            "Critical density [internal units]": [c.critical_density * c.E(a) ** 2],
        }.items():
            cosmo.attrs[key] = value
        f.create_group("Policy").attrs["cosmological integration"] = [1]
        params = f.create_group("Parameters")
        for key, value in {"InitialConditions:periodic": "1", "Cosmology:h": repr(c.h),
                           "Cosmology:Omega_cdm": repr(c.Omega_m - c.Omega_b), "Cosmology:Omega_b": repr(c.Omega_b),
                           "Cosmology:Omega_lambda": repr(c.Omega_Lambda), "Cosmology:a_begin": repr(a)}.items():
            params.attrs[key] = np.bytes_(value)
        hydro = f.create_group("HydroScheme")
        hydro.attrs["Adiabatic index"] = [snap.gamma]
        hydro.attrs["Scheme"] = np.bytes_("DISPH/SSPH (SPH-DI for LAMMPS)")
        hydro.attrs["Kernel function"] = np.bytes_(_KERNEL_NAMES[snap.kernel])
        hydro.attrs["Kernel gamma"] = [KERNEL_GAMMA[snap.kernel]]
        hydro.attrs["Mean molecular weight"] = [snap.mu]
        f.create_group("GravityScheme")
        f.create_group("SubgridScheme")
        code = f.create_group("Code")
        code.attrs["Code"] = np.bytes_("SPH-DI (LAMMPS plugin), SWIFT snapshot layout")
        for ptype, fields in sorted(snap.particles.items()):
            g = f.create_group(f"PartType{ptype}")
            if "InternalEnergies" in fields:   # SWIFT's gas temperature, in K
                fields = {**fields, "Temperatures": units.temperature_from_internal_energy(
                    fields["InternalEnergies"], snap.mu, snap.gamma)}
            for name, values in fields.items():
                data = np.asarray(values)
                _, a_exp_of, physical, _ = FIELDS[name]
                if physical:  # stored co-moving, as SWIFT does
                    data = data * a ** -a_exp_of(snap.gamma)
                ds = g.create_dataset(name, data=data.astype(np.int64) if name == "ParticleIDs" else data)
                for key, value in _unit_attributes(name, snap.gamma, a).items():
                    ds.attrs[key] = value


def _attr(attrs, key, default=None):
    if key not in attrs:
        if default is None:
            raise KeyError(key)
        return default
    value = attrs[key]
    if isinstance(value, bytes):
        value = value.decode()
    return value[0] if isinstance(value, np.ndarray) and value.shape and value.size == 1 else value


def _file_units(f):
    """(U_L, U_M, U_t) of a file in CGS, or None without unit metadata."""
    for group in ("Units", "InternalCodeUnits"):
        if group in f:
            g = f[group].attrs
            return tuple(float(_attr(g, k)) for k in ("Unit length in cgs (U_L)", "Unit mass in cgs (U_M)",
                                                       "Unit time in cgs (U_t)"))
    if "Parameters" in f and "UnitLength_in_cm" in f["Parameters"].attrs:  # GADGET-4
        g = f["Parameters"].attrs
        length, mass, vel = (float(_attr(g, k)) for k in ("UnitLength_in_cm", "UnitMass_in_g",
                                                          "UnitVelocity_in_cm_per_s"))
        return length, mass, length / vel
    return None


def _to_code_factor(file_units, exponents):
    """Factor from file units to code units of a field with (L, M, t) exponents
    (exactly 1 when the file uses the code units)."""
    el, em, et = exponents
    length, mass, time = file_units
    factor = 1.0
    for value, code, e in ((length, units.UNIT_LENGTH_CGS, el), (mass, units.UNIT_MASS_CGS, em),
                           (time, units.UNIT_TIME_CGS, et)):
        if e and value != code:
            factor *= (value / code) ** e
    return factor


def _wrap(x, box):
    """Positions in [0, box) (np.mod can round a tiny negative up to box itself)."""
    x = np.mod(x, box)
    return np.where(x >= box, x - box, x)


def _is_swift_layout(f):
    """Whether particle datasets carry SWIFT's unit attributes."""
    for ptype in range(N_TYPES):
        g = f.get(f"PartType{ptype}")
        if g is not None and "Coordinates" in g:
            return "U_L exponent" in g["Coordinates"].attrs
    return False


def _cosmology_from_swift(f):
    c = f["Cosmology"].attrs
    return Cosmology(Omega_m=float(_attr(c, "Omega_m")), Omega_Lambda=float(_attr(c, "Omega_lambda")),
                     h=float(_attr(c, "h")), Omega_b=float(_attr(c, "Omega_b", 0.0)))


def read_snapshot(path):
    """Read a SWIFT-layout file (written by :func:`write_snapshot`, or a SWIFT
    snapshot) into a :class:`Snapshot` in code units and this module's
    conventions: the Units group and each dataset's exponents convert the
    units; "Value stored as physical" and the a-scale exponents convert
    comoving/physical where SWIFT and these conventions differ (a SWIFT
    snapshot's comoving InternalEnergies become physical).  Values already in
    code units and conventions are returned bit for bit."""
    with h5py.File(path, "r") as f:
        if not _is_swift_layout(f):
            raise ValueError(f"{path}: particle datasets have no SWIFT unit attributes; "
                             "read GADGET-layout files with read_gadget")
        h = f["Header"].attrs
        a = float(_attr(h, "Scale-factor"))
        file_units = _file_units(f)
        gamma = float(_attr(f["HydroScheme"].attrs, "Adiabatic index", 5.0 / 3.0)) if "HydroScheme" in f else 5.0 / 3.0
        kernel = "cubic"
        if "HydroScheme" in f and "Kernel function" in f["HydroScheme"].attrs:
            name = _attr(f["HydroScheme"].attrs, "Kernel function")
            kernel = next((k for k, v in _KERNEL_NAMES.items() if v == name), "cubic")
        box = np.broadcast_to(np.asarray(h["BoxSize"], float), (3,)) * _to_code_factor(file_units, (1, 0, 0))
        particles = {}
        for ptype in range(N_TYPES):
            if f"PartType{ptype}" not in f:
                continue
            fields = {}
            for name, ds in f[f"PartType{ptype}"].items():
                if name not in FIELDS:
                    continue
                exps, a_exp_of, physical_here, _ = FIELDS[name]
                values = ds[...]
                if name == "ParticleIDs":
                    fields[name] = values.astype(np.int64)
                    continue
                values = values.astype(float)
                factor = _to_code_factor(file_units, exps[:3])   # kelvin in both
                stored_physical = int(_attr(ds.attrs, "Value stored as physical", 0)) == 1
                a_exp = float(_attr(ds.attrs, "a-scale exponent", a_exp_of(gamma)))
                if stored_physical != physical_here and a_exp:
                    factor *= a ** a_exp if physical_here else a ** -a_exp
                fields[name] = values * factor if factor != 1.0 else values
            particles[ptype] = fields
        time = float(_attr(h, "Time")) * _to_code_factor(file_units, (0, 0, 1))
        mu = float(_attr(f["HydroScheme"].attrs, "Mean molecular weight", DEFAULT_MU)) if "HydroScheme" in f \
            else DEFAULT_MU
        return Snapshot(box=box, scale_factor=a, time=time, cosmology=_cosmology_from_swift(f), gamma=gamma,
                        particles=particles, kernel=kernel, run_name=str(_attr(h, "RunName", "SPH-DI")), mu=mu)


def read_gadget(path, length_unit=None, mass_unit="1e10 Msun", velocity_unit="km/s", h_scaled=True,
                sqrt_a_velocities=True, gamma=5.0 / 3.0):
    """Read a GADGET-layout HDF5 initial-conditions file (GADGET-2/3/4, MUSIC,
    N-GenIC, SWIFT ICs) into a :class:`Snapshot` in code units.

    Header: NumPart_ThisFile, MassTable, Time (the scale factor), BoxSize,
    HubbleParam, Omega0, OmegaLambda (OmegaBaryon if present, else from the
    gas mass fraction).  PartType0/1: Coordinates, Velocities, ParticleIDs,
    Masses (or the MassTable entry), PartType0 InternalEnergy (physical u).

    * units: from the file's Units group (SWIFT ICs) or Parameters (GADGET-4);
      otherwise ``length_unit`` must be given (GADGET-2's default is "kpc"),
      ``mass_unit`` and ``velocity_unit`` default to GADGET's 1e10 Msun, km/s;
    * ``h_scaled``: lengths in length_unit/h and masses in mass_unit/h (GADGET's
      convention; False for files without h factors, e.g. SWIFT ICs);
    * ``sqrt_a_velocities``: the file's velocities are GADGET's u = v_pec /
      sqrt(a) (True for GADGET files), converted to peculiar velocities.
    """
    with h5py.File(path, "r") as f:
        h = f["Header"].attrs
        nfiles = int(_attr(h, "NumFilesPerSnapshot", 1))
        if nfiles != 1:
            raise ValueError(f"{path}: NumFilesPerSnapshot = {nfiles}; only single-file ICs are read")
        counts = np.asarray(h["NumPart_ThisFile"], np.int64)
        mass_table = np.asarray(h["MassTable"], float) if "MassTable" in h else np.zeros(len(counts))
        a = float(_attr(h, "Time"))
        hubble = float(_attr(h, "HubbleParam"))
        file_units = _file_units(f)
        if file_units is None:
            if length_unit is None:
                raise ValueError(f"{path} states no units: give length_unit (e.g. 'kpc', GADGET-2's default, "
                                 "or 'Mpc'); mass_unit and velocity_unit default to 1e10 Msun and km/s")
            length = units.to_code(length_unit) * units.UNIT_LENGTH_CGS
            mass = units.to_code(mass_unit) * units.UNIT_MASS_CGS
            vel = units.to_code(velocity_unit) * units.UNIT_VELOCITY_CGS
            file_units = (length, mass, length / vel)
        hl = 1.0 / hubble if h_scaled else 1.0
        to_length = _to_code_factor(file_units, (1, 0, 0)) * hl
        to_mass = _to_code_factor(file_units, (0, 1, 0)) * hl
        to_velocity = _to_code_factor(file_units, (1, 0, -1)) * (np.sqrt(a) if sqrt_a_velocities else 1.0)
        to_energy = _to_code_factor(file_units, (2, 0, -2))
        box = np.broadcast_to(np.asarray(h["BoxSize"], float), (3,)) * to_length
        particles = {}
        for ptype in (GAS, DARK_MATTER):
            if ptype >= len(counts) or counts[ptype] == 0:
                continue
            g = f[f"PartType{ptype}"]
            n = int(counts[ptype])
            fields = {"Coordinates": g["Coordinates"][...].astype(float) * to_length,
                      "Velocities": g["Velocities"][...].astype(float) * to_velocity,
                      "Masses": (g["Masses"][...].astype(float) if "Masses" in g
                                 else np.full(n, mass_table[ptype])) * to_mass,
                      "ParticleIDs": g["ParticleIDs"][...].astype(np.int64)}
            if ptype == GAS:
                name = "InternalEnergy" if "InternalEnergy" in g else "InternalEnergies"
                if np.atleast_1d(h.get("Flag_Entropy_ICs", 0))[0]:
                    raise ValueError(f"{path}: Flag_Entropy_ICs is set (entropies, not internal energies)")
                fields["InternalEnergies"] = g[name][...].astype(float) * to_energy
            fields["Coordinates"] = _wrap(fields["Coordinates"], box)
            particles[ptype] = fields
        gas_mass = particles[GAS]["Masses"].sum() if GAS in particles else 0.0
        total = sum(p["Masses"].sum() for p in particles.values())
        omega_m = float(_attr(h, "Omega0"))
        omega_b = float(_attr(h, "OmegaBaryon")) if "OmegaBaryon" in h else omega_m * gas_mass / total
        cosmo = Cosmology(Omega_m=omega_m, Omega_Lambda=float(_attr(h, "OmegaLambda")), h=hubble, Omega_b=omega_b)
        return Snapshot(box=box, scale_factor=a, time=float(cosmo.time(a)), cosmology=cosmo, gamma=gamma,
                        particles=particles, run_name=os.path.basename(str(path)))


def write_gadget(path, snap):
    """Write ``snap`` as GADGET-layout HDF5 initial conditions (what GADGET-2/3/4,
    AREPO and SWIFT start from): Header scalars (Time = a, BoxSize, Omega0,
    OmegaLambda, OmegaBaryon, HubbleParam, NumPart_*, MassTable = 0), and per
    type Coordinates and Masses with GADGET's 1/h (Mpc/h, 1e10 Msun/h),
    Velocities as v_pec / sqrt(a) in km/s, ParticleIDs, gas InternalEnergy
    (physical u, (km/s)^2) and SmoothingLength.  A SWIFT-style ``Units`` group
    states the units (SWIFT reads it; give it ``cleanup_h_factors`` and
    ``cleanup_velocity_factors``).  :func:`read_gadget` reads it back."""
    c, a = snap.cosmology, float(snap.scale_factor)
    counts = np.zeros(6, dtype=np.uint32)
    for ptype, fields in snap.particles.items():
        counts[ptype] = len(fields["ParticleIDs"])
    box = np.broadcast_to(np.asarray(snap.box, float), (3,))
    if np.any(box != box[0]):
        raise ValueError(f"GADGET boxes are cubic; this one is {box}")
    with h5py.File(path, "w") as f:
        header = f.create_group("Header").attrs
        for key, value in {
            "NumPart_ThisFile": counts, "NumPart_Total": counts, "NumPart_Total_HighWord": np.zeros(6, np.uint32),
            "MassTable": np.zeros(6), "Time": a, "Redshift": snap.redshift, "BoxSize": box[0] * c.h,
            "NumFilesPerSnapshot": 1, "Omega0": c.Omega_m, "OmegaLambda": c.Omega_Lambda,
            "OmegaBaryon": c.Omega_b, "HubbleParam": c.h, "Flag_Sfr": 0, "Flag_Cooling": 0,
            "Flag_StellarAge": 0, "Flag_Metals": 0, "Flag_Feedback": 0, "Flag_DoublePrecision": 1,
            "Flag_Entropy_ICs": 0,
        }.items():
            header[key] = value
        g = f.create_group("Units")
        for key, value in _units_attributes().items():
            g.attrs[key] = value
        for ptype, fields in sorted(snap.particles.items()):
            g = f.create_group(f"PartType{ptype}")
            g["Coordinates"] = fields["Coordinates"] * c.h
            g["Velocities"] = fields["Velocities"] / np.sqrt(a)
            g["Masses"] = fields["Masses"] * c.h
            g["ParticleIDs"] = np.asarray(fields["ParticleIDs"], np.int64)
            if ptype == GAS:
                g["InternalEnergy"] = fields["InternalEnergies"]
                if "SmoothingLengths" in fields:
                    g["SmoothingLength"] = fields["SmoothingLengths"] * c.h


def read_hdf5(path, **gadget_options):
    """:func:`read_snapshot` for SWIFT-layout files, else :func:`read_gadget`."""
    with h5py.File(path, "r") as f:
        swift = _is_swift_layout(f)
    return read_snapshot(path) if swift else read_gadget(path, **gadget_options)


def load_with_yt(path):
    """Open a SWIFT-layout file with yt's SWIFT frontend.

    yt 4.4's frontend converts the one-element header attributes SWIFT writes
    (Dimension, Time, Redshift, the Units values) with int()/float(), which
    numpy >= 2.4 refuses for arrays of shape (1,); swiftsimio and pynbody need
    those arrays.  This subclass of yt's SwiftDataset hands the frontend the
    scalars and changes nothing else (yt.load picks it for SWIFT files from
    then on, as the most derived class)."""
    global _YT_SWIFT
    import yt
    from yt.frontends.swift.api import SwiftDataset

    if _YT_SWIFT is None:
        class SwiftDatasetScalarHeader(SwiftDataset):
            def _get_info_attributes(self, dataset):
                return {k: v[0] if isinstance(v, np.ndarray) and v.shape == (1,) else v
                        for k, v in super()._get_info_attributes(dataset).items()}
        _YT_SWIFT = SwiftDatasetScalarHeader
    return yt.load(path)


_YT_SWIFT = None


# ---------------------------------------------------------------------------
# LAMMPS <-> snapshot
# ---------------------------------------------------------------------------


def _gas_fields(rho, u, gamma, a, h=None):
    fields = {"InternalEnergies": u, "Densities": rho, "Pressures": (gamma - 1.0) * rho * u / a ** 3}
    if h is not None:
        fields["SmoothingLengths"] = h
    return fields


def snapshot_from_scene(scene, scale_factor, cosmology, time=None, gas_types=(1,), ids=None, nngb=50.0,
                        kernel="cubic"):
    """A :class:`Snapshot` of a :class:`sphdi.scenes.Scene` (code units, this
    module's conventions): particles of ``gas_types`` are gas, the others dark
    matter; IDs 1..N in scene order (those of :func:`sphdi.lammps_data.write_data`).
    A scene has no smoothing lengths: the gas gets those of its mean density,
    ``nngb`` particles inside the kernel support (what tools such as yt need
    to deposit the gas)."""
    a = float(scale_factor)
    volume = np.prod([hi - lo for lo, hi in scene.box])
    ids = np.arange(1, scene.n + 1) if ids is None else np.asarray(ids)
    is_gas = np.isin(scene.type, gas_types)
    particles = {}
    for ptype, sel in ((GAS, is_gas), (DARK_MATTER, ~is_gas)):
        if not sel.any():
            continue
        fields = {"Coordinates": scene.x[sel], "Velocities": scene.v[sel], "Masses": scene.mass[sel],
                  "ParticleIDs": ids[sel]}
        if ptype == GAS:
            support = (3.0 * nngb * volume / (4.0 * np.pi * sel.sum())) ** (1.0 / 3.0)
            h = np.full(sel.sum(), support / KERNEL_GAMMA[kernel])
            fields.update(_gas_fields(scene.rho[sel], scene.u[sel], scene.gamma, a, h))
        particles[ptype] = fields
    box = np.array([hi - lo for lo, hi in scene.box])
    if any(lo != 0.0 for lo, _ in scene.box):
        raise ValueError("SWIFT boxes start at the origin; shift the scene to [0, L)")
    return Snapshot(box=box, scale_factor=a, time=float(cosmology.time(a)) if time is None else time,
                    cosmology=cosmology, gamma=scene.gamma, particles=particles, kernel=kernel,
                    run_name=scene.meta.get("name", "SPH-DI"))


def snapshot_from_data(path, scale_factor, cosmology, gamma=5.0 / 3.0, gas_types=(1,)):
    """A :class:`Snapshot` of a LAMMPS data file (:func:`sphdi.lammps_data.read_data`)
    of a comoving run: its esph is m u_c (see
    :func:`sphdi.cosmo_scenes.write_comoving_data`), the snapshot's u physical."""
    d = lammps_data.read_data(path)
    mass = np.array([d["masses"][t] for t in d["type"]])
    u = physical_internal_energy(d["esph"] / mass, scale_factor, gamma)
    scene = Scene(x=d["x"], v=d["v"], mass=mass, u=u, rho=d["rho"], type=d["type"], box=d["box"],
                  dimension=3, periodic=(True, True, True), gamma=gamma)
    return snapshot_from_scene(scene, scale_factor, cosmology, gas_types=gas_types, ids=d["id"])


def scene_from_snapshot(snap):
    """The :class:`sphdi.scenes.Scene` of a snapshot, particles in ID order, gas
    type 1 and dark matter type 2 (1 without gas); one mass per type, as LAMMPS'
    per-type masses need."""
    parts = [(p, snap.particles[p]) for p in (GAS, DARK_MATTER) if p in snap.particles]
    x, v, m, u, rho, t, ids = [], [], [], [], [], [], []
    for k, (ptype, fields) in enumerate(parts, start=1):
        n = len(fields["ParticleIDs"])
        masses = fields["Masses"]
        if np.any(masses != masses[0]):
            raise ValueError(f"PartType{ptype} has several particle masses; LAMMPS' atom_style sph needs one "
                             "mass per atom type")
        x.append(fields["Coordinates"])
        v.append(fields["Velocities"])
        m.append(masses)
        u.append(fields["InternalEnergies"] if ptype == GAS else np.zeros(n))
        # files without densities (GADGET ICs): the mean gas density, LAMMPS' first guess
        mean = np.full(n, masses.sum() / np.prod(snap.box))
        rho.append(fields.get("Densities", mean) if ptype == GAS else np.zeros(n))
        t.append(np.full(n, k))
        ids.append(fields["ParticleIDs"])
    ids = np.concatenate(ids)
    order = np.argsort(ids, kind="stable")
    box = tuple((0.0, float(L)) for L in snap.box)
    return Scene(x=np.concatenate(x)[order], v=np.concatenate(v)[order], mass=np.concatenate(m)[order],
                 u=np.concatenate(u)[order], rho=np.concatenate(rho)[order], type=np.concatenate(t)[order],
                 box=box, dimension=3, periodic=(True, True, True), gamma=snap.gamma,
                 meta={"name": snap.run_name, "scale_factor": snap.scale_factor, "ids": ids[order]})


def write_data_from_snapshot(path, snap, atom_style="hybrid sph charge"):
    """Write a snapshot (e.g. published ICs read with :func:`read_hdf5`) as a
    LAMMPS data file for fix disph/cosmo (atom IDs renumbered 1..N in ID order;
    esph = m u_c, the comoving energy)."""
    scene = scene_from_snapshot(snap)
    cosmo_scenes.write_comoving_data(path, scene, atom_style=atom_style,
                                     title=f"{snap.run_name} at a = {snap.scale_factor:.9g} "
                                           f"(z = {snap.redshift:.9g}), box {snap.box[0]:.9g} Mpc comoving "
                                           "(sphdi.snapshots)")
    return scene


# the gas columns of a `dump custom` frame the converter reads by default, the
# first set the frame has: named by dump_modify colname (as sphdi.run's dumps
# are), or the columns 1, 4, 5 of a compute disph/atom "st" without keywords
DEFAULT_DUMP_COLUMNS = ({"h": "h", "rho": "rho", "u": "u"}, {"h": "c_st[1]", "rho": "c_st[4]", "u": "c_st[5]"})


def snapshot_from_dump(frame, masses, cosmology, scale_factor=None, gamma=5.0 / 3.0, gas_types=(1,),
                       kernel="cubic", columns=None, energy="comoving"):
    """A :class:`Snapshot` of one frame of :func:`sphdi.lammps_data.read_dump`.

    The frame needs id, type, x, y, z, vx, vy, vz, and for the gas the columns
    named in ``columns`` {"h": ..., "rho": ..., "u": ...} (default: the first
    of :data:`DEFAULT_DUMP_COLUMNS` the frame has; h is LAMMPS' smoothing
    length, support 2h, rescaled to SWIFT's h = 2 h_LAMMPS / kernel_gamma; rho
    comoving; u the comoving u_c = esph/m of fix disph/cosmo with ``energy``
    "comoving", the default, or physical with "physical").  Masses come from the frame's ``mass`` column or
    ``masses`` {type: mass}.  The scale factor is ``scale_factor``, else that
    of the frame's time read as cosmic time in U_t.
    """
    if energy not in ("comoving", "physical"):
        raise ValueError(f"energy must be 'comoving' or 'physical', got {energy!r}")
    if columns is None:
        columns = next((c for c in DEFAULT_DUMP_COLUMNS if all(v in frame for v in c.values())),
                       DEFAULT_DUMP_COLUMNS[0])
    if scale_factor is None:
        if frame.get("time") is None:
            raise ValueError("the dump frame has no ITEM: TIME; give scale_factor")
        scale_factor = float(cosmology.scale_factor(frame["time"]))
    a = float(scale_factor)
    box = frame["box"][:, 1] - frame["box"][:, 0]
    x = np.column_stack([frame[k] for k in ("x", "y", "z")]) - frame["box"][:, 0]
    v = np.column_stack([frame[k] for k in ("vx", "vy", "vz")])
    ptype = frame["type"]
    mass = frame["mass"] if "mass" in frame else np.array([masses[int(t)] for t in ptype])
    is_gas = np.isin(ptype, gas_types)
    particles = {}
    for p, sel in ((GAS, is_gas), (DARK_MATTER, ~is_gas)):
        if not sel.any():
            continue
        fields = {"Coordinates": _wrap(x[sel], box), "Velocities": v[sel], "Masses": mass[sel],
                  "ParticleIDs": frame["id"][sel]}
        if p == GAS:
            missing = [c for c in columns.values() if c not in frame]
            if missing:
                raise ValueError(f"dump columns {missing} missing (have {frame['columns']}); "
                                 "dump them or pass columns={'h': ..., 'rho': ..., 'u': ...}")
            h = 2.0 * frame[columns["h"]][sel] / KERNEL_GAMMA[kernel]
            u = frame[columns["u"]][sel]
            if energy == "comoving":
                u = physical_internal_energy(u, a, gamma)
            fields.update(_gas_fields(frame[columns["rho"]][sel], u, gamma, a, h))
        particles[p] = fields
    time = frame["time"] if frame.get("time") is not None else float(cosmology.time(a))
    return Snapshot(box=box, scale_factor=a, time=time, cosmology=cosmology, gamma=gamma, particles=particles,
                    kernel=kernel, run_name="SPH-DI")


def main(argv=None):
    """python -m sphdi.snapshots {dump,ics-to-data} ... (also ``python -m sphdi snapshot`` / ``ics-to-data``)."""
    parser = argparse.ArgumentParser(prog="python -m sphdi.snapshots", description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("snapshot", help="LAMMPS dump frames -> SWIFT-layout HDF5 snapshots")
    p.add_argument("dumps", nargs="+")
    p.add_argument("--ics", required=True, help="the HDF5 IC file of the run (cosmology, gamma, masses)")
    p.add_argument("-o", "--output", required=True,
                   help="output name; '{step}' is replaced by the time step (default: <output>_<step>.hdf5)")
    p.add_argument("--kernel", default="cubic", choices=sorted(KERNEL_GAMMA))
    p.add_argument("--columns", nargs=3, metavar=("H", "RHO", "U"), help="dump columns of h, rho, u")
    p.add_argument("--energy", choices=("comoving", "physical"), default="comoving",
                   help="the dump's u: comoving u_c = esph/m of fix disph/cosmo (default) or physical")
    p = sub.add_parser("ics-to-data", help="SWIFT or GADGET HDF5 ICs -> LAMMPS data file")
    p.add_argument("ics")
    p.add_argument("-o", "--output", required=True)
    p.add_argument("--length-unit", help="GADGET length unit if the file states none (e.g. kpc, Mpc)")
    p.add_argument("--no-h-scaling", action="store_true", help="lengths and masses have no 1/h factors")
    p.add_argument("--no-sqrt-a", action="store_true", help="velocities are peculiar, not GADGET's v/sqrt(a)")
    p.add_argument("--atom-style", default="hybrid sph charge", choices=lammps_data.ATOM_STYLES)
    args = parser.parse_args(argv)
    if args.command == "snapshot":
        ics = read_hdf5(args.ics)
        masses = {}
        for t, ptype in enumerate([p for p in (GAS, DARK_MATTER) if p in ics.particles], start=1):
            masses[t] = float(ics.particles[ptype]["Masses"][0])
        columns = dict(zip(("h", "rho", "u"), args.columns)) if args.columns else None
        gas_types = (1,) if GAS in ics.particles else ()
        for dump in args.dumps:
            for frame in lammps_data.read_dump(dump):
                snap = snapshot_from_dump(frame, masses, ics.cosmology, gamma=ics.gamma, gas_types=gas_types,
                                          kernel=args.kernel, columns=columns, energy=args.energy)
                out = (args.output.format(step=frame["timestep"]) if "{step}" in args.output
                       else f"{os.path.splitext(args.output)[0]}_{frame['timestep']:06d}.hdf5")
                write_snapshot(out, snap)
                print(f"{out}: z = {snap.redshift:.4g}")
    else:
        snap = read_hdf5(args.ics, length_unit=args.length_unit, h_scaled=not args.no_h_scaling,
                         sqrt_a_velocities=not args.no_sqrt_a)
        scene = write_data_from_snapshot(args.output, snap, atom_style=args.atom_style)
        print(f"{args.output}: {scene.n} particles at z = {snap.redshift:.6g}, box {snap.box[0]:.6g} Mpc")
    return 0


if __name__ == "__main__":
    sys.exit(main())
