"""LAMMPS file I/O for SPH-DI scenes (pure numpy).

* :func:`write_data` / :func:`read_data`: data files for ``atom_style sph``.
  Atoms line format (LAMMPS ``AtomVecSPH``): ``atom-ID atom-type rho esph cv x y z``
  with ``esph = m u`` the per-particle (extensive) internal energy and cv = 1;
  for ``atom_style hybrid sph charge`` (self-gravity through a kspace solver,
  which acts on charges): ``atom-ID atom-type x y z rho esph cv q``, q = 0
  (pair grav/long sets the charges).
  atom_style sph has per-type masses, so every particle of a type must have the
  same mass (Masses section); velocities go to the Velocities section.
* :func:`read_dump`: dumps written by ``dump custom`` (any columns): text (plain
  or .gz) or LAMMPS' binary format (a file name ending in .bin).
"""

import gzip

import numpy as np

_INTEGER_COLUMNS = {"id", "type", "mol", "proc", "procp1", "ix", "iy", "iz"}


def _open_text(path):
    return gzip.open(path, "rt") if str(path).endswith(".gz") else open(path)


ATOM_STYLES = ("sph", "hybrid sph charge")


def write_data(path, scene, title=None, atom_style="sph"):
    """Write ``scene`` (a :class:`sphdi.scenes.Scene`) as a LAMMPS data file for
    ``atom_style`` sph or hybrid sph charge.

    Atom IDs are 1..N in scene order; atom types = 1..max(scene.type), each of
    which must be present.  Box bounds are ``scene.box``; positions must lie in
    [lo, hi) of each periodic axis (ValueError otherwise).  Numbers are written
    with 17 significant digits, i.e. exactly.
    """
    if atom_style not in ATOM_STYLES:
        raise ValueError(f"atom_style must be one of {ATOM_STYLES}, got {atom_style!r}")
    ptype = np.asarray(scene.type, dtype=int)
    n_types = int(ptype.max())
    masses = []
    for t in range(1, n_types + 1):
        m = scene.mass[ptype == t]
        if m.size == 0:
            raise ValueError(f"atom type {t} has no particles")
        if np.any(m != m[0]):
            raise ValueError(f"atom_style sph needs one mass per type; type {t} has several")
        masses.append(m[0])
    x = np.asarray(scene.x, dtype=float)
    for d, (lo, hi) in enumerate(scene.box):
        if scene.periodic[d] and (np.any(x[:, d] < lo) or np.any(x[:, d] >= hi)):
            raise ValueError(f"positions outside the periodic box along axis {d}")
    esph = scene.mass * scene.u
    title = title or f"SPH-DI scene {scene.meta.get('name', '')} (sphdi.lammps_data)"
    ids = np.arange(1, len(x) + 1)
    with open(path, "w") as out:
        out.write(f"LAMMPS data file: {title}\n\n")
        out.write(f"{len(x)} atoms\n{n_types} atom types\n\n")
        for (lo, hi), name in zip(scene.box, "xyz"):
            out.write(f"{lo:.17g} {hi:.17g} {name}lo {name}hi\n")
        out.write("\nMasses\n\n")
        out.writelines(f"{t} {m:.17g}\n" for t, m in enumerate(masses, start=1))
        if atom_style == "sph":
            out.write("\nAtoms # sph\n\n")
            cols = np.column_stack([scene.rho, esph, np.ones(len(x)), x])
        else:
            out.write("\nAtoms # hybrid\n\n")
            cols = np.column_stack([x, scene.rho, esph, np.ones(len(x)), np.zeros(len(x))])
        out.writelines(f"{i} {t} " + " ".join(f"{c:.17g}" for c in row) + "\n"
                       for i, t, row in zip(ids, ptype, cols))
        out.write("\nVelocities\n\n")
        out.writelines(f"{i} " + " ".join(f"{c:.17g}" for c in row) + "\n"
                       for i, row in zip(ids, np.asarray(scene.v, dtype=float)))


def read_data(path):
    """Parse a data file written by :func:`write_data` (atom_style sph, or
    hybrid sph charge: an ``Atoms # hybrid`` section).

    Returns dict with ``box`` ((xlo, xhi), (ylo, yhi), (zlo, zhi)), ``masses``
    {type: mass}, ``atom_style``, and per-atom arrays sorted by id: ``id``,
    ``type``, ``rho``, ``esph``, ``cv``, ``x`` (N, 3), ``v`` (N, 3; zeros without
    a Velocities section).
    """
    with _open_text(path) as f:
        raw = f.read().splitlines()
    atom_style = "sph"
    for line in raw:
        if line.strip().startswith("Atoms") and "#" in line:
            atom_style = "hybrid sph charge" if line.split("#")[1].split()[0] == "hybrid" else "sph"
    lines = [line.split("#")[0].strip() for line in raw]
    header, box, sections, current = {}, {}, {}, None
    for line in lines[1:]:
        if not line:
            continue
        words = line.split()
        if words[0] in ("Masses", "Atoms", "Velocities"):
            current = words[0]
            sections[current] = []
        elif current is None:
            if words[1:] in (["atoms"], ["atom", "types"]):
                header[words[-1]] = int(words[0])
            elif len(words) == 4 and words[2].endswith("lo"):
                box[words[2][0]] = (float(words[0]), float(words[1]))
        else:
            sections[current].append(words)
    atoms = np.array(sections["Atoms"], dtype=float)
    if len(atoms) != header["atoms"]:
        raise ValueError("atom count in the header does not match the Atoms section")
    order = np.argsort(atoms[:, 0])
    atoms = atoms[order]
    v = np.zeros((len(atoms), 3))
    if "Velocities" in sections:
        vel = np.array(sections["Velocities"], dtype=float)
        v = vel[np.argsort(vel[:, 0])][:, 1:4]
    if atom_style == "sph":
        rho, esph, cv, x = atoms[:, 2], atoms[:, 3], atoms[:, 4], atoms[:, 5:8]
    else:
        x, rho, esph, cv = atoms[:, 2:5], atoms[:, 5], atoms[:, 6], atoms[:, 7]
    return {
        "box": (box["x"], box["y"], box["z"]),
        "masses": {int(w[0]): float(w[1]) for w in sections["Masses"]},
        "atom_style": atom_style,
        "id": atoms[:, 0].astype(int), "type": atoms[:, 1].astype(int),
        "rho": rho, "esph": esph, "cv": cv, "x": x, "v": v,
    }


def read_dump(path):
    """Parse a LAMMPS dump (``dump custom``/``atom``): text, plain or .gz, or
    binary (``dump custom`` to a file whose name ends in .bin).

    Returns a list with one dict per snapshot: ``timestep`` (int), ``time``
    (float, if the dump has ``ITEM: TIME``, else None), ``natoms``, ``box``
    ((3, 2) array of lo/hi, or (3, 3) with tilt factors for triclinic boxes),
    ``box_flags`` (the text after ``BOX BOUNDS``), ``columns`` (names in file
    order) and one numpy array per column, rows sorted by ``id`` when present.
    Columns id/type/mol/proc/ix/iy/iz are integers, other numeric columns
    floats, non-numeric ones (e.g. element) strings.  A column is keyed by the
    name in the dump's header, i.e. the one ``dump_modify colname`` gave it
    (the dumps of :mod:`sphdi.run` name h, n, P, rho and u so).
    """
    if str(path).endswith(".bin"):
        return _read_binary_dump(path)
    with _open_text(path) as f:
        lines = f.read().splitlines()
    snapshots, i, snap, time = [], 0, None, None
    while i < len(lines):
        line = lines[i].strip()
        i += 1
        if not line.startswith("ITEM:"):
            continue
        item = line[5:].strip()
        if item == "TIME":  # LAMMPS writes it before TIMESTEP
            time = float(lines[i].split()[0])
            i += 1
        elif item == "TIMESTEP":
            snap = {"timestep": int(lines[i].split()[0]), "time": time}
            snapshots.append(snap)
            time = None
            i += 1
        elif item == "NUMBER OF ATOMS":
            snap["natoms"] = int(lines[i].split()[0])
            i += 1
        elif item.startswith("BOX BOUNDS"):
            snap["box_flags"] = item[len("BOX BOUNDS"):].strip()
            snap["box"] = np.array([[float(w) for w in lines[i + k].split()] for k in range(3)])
            i += 3
        elif item.startswith("ATOMS"):
            names = item.split()[1:]
            block = lines[i:i + snap["natoms"]]
            i += snap["natoms"]
            snap["columns"] = names
            try:    # every column numeric: one conversion of all the words
                table = np.array(" ".join(block).split(), dtype=float).reshape(snap["natoms"], len(names))
                numeric = True
            except ValueError:
                table = np.array([line.split() for line in block], dtype=str).reshape(snap["natoms"], len(names))
                numeric = False
            for k, name in enumerate(names):
                col = table[:, k]
                if name in _INTEGER_COLUMNS:
                    snap[name] = col.astype(np.int64)
                elif numeric:
                    snap[name] = col.copy()
                else:
                    try:
                        snap[name] = col.astype(float)
                    except ValueError:
                        snap[name] = col
            _sort_by_id(snap)
        else:
            # Unknown item (e.g. UNITS): its value is on the next line.
            i += 1
    return snapshots


def _sort_by_id(snap):
    if "id" in snap:
        order = np.argsort(snap["id"], kind="stable")
        for name in snap["columns"]:
            snap[name] = snap[name][order]


# the binary dump of dump custom (LAMMPS' DumpCustom::header_binary and
# write_binary): per snapshot a magic string behind its negated length, the
# endianness and format revision, the step, the atom count, the box (bounds, and
# the tilt factors of a triclinic box), the number of columns, the unit style
# (length 0: none), whether a time follows, the column names, then the blocks of
# the writing processors, each its count of doubles and those doubles
_BINARY_MAGIC = b"DUMPCUSTOM"
_BOUNDARY = "pfsm"    # LAMMPS' boundary codes 0-3


def _read_binary_dump(path):
    with open(path, "rb") as f:
        data = f.read()
    pos, snapshots = 0, []

    def take(fmt_dtype, count=1):
        nonlocal pos
        dtype = np.dtype(fmt_dtype)
        if pos + dtype.itemsize * count > len(data):
            raise ValueError(f"{path}: binary dump ends inside a snapshot (byte {pos} of {len(data)})")
        values = np.frombuffer(data, dtype=dtype, count=count, offset=pos)
        pos += dtype.itemsize * count
        return values

    def text(length):
        nonlocal pos
        value = data[pos:pos + length].decode()
        pos += length
        return value

    while pos < len(data):
        marker = int(take("<i8")[0])
        if marker >= 0 or text(-marker).encode() != _BINARY_MAGIC:
            raise ValueError(f"{path}: not a LAMMPS binary dump custom file of the current format "
                             f"(no {_BINARY_MAGIC.decode()} header at byte {pos})")
        endian, _revision = take("<i4", 2)
        if endian != 1:
            raise ValueError(f"{path}: binary dump of another byte order (endian flag {endian})")
        step, natoms = (int(v) for v in take("<i8", 2))
        triclinic = int(take("<i4")[0])
        if triclinic not in (0, 1):
            raise ValueError(f"{path}: general triclinic boxes are not read (flag {triclinic})")
        boundary = take("<i4", 6)
        bounds = take("<f8", 9 if triclinic else 6)
        flags = " ".join(_BOUNDARY[boundary[2 * k]] + _BOUNDARY[boundary[2 * k + 1]] for k in range(3))
        if triclinic:
            box = np.column_stack([bounds[:6].reshape(3, 2), bounds[6:]])
            flags = "xy xz yz " + flags
        else:
            box = bounds.reshape(3, 2).copy()
        nfield = int(take("<i4")[0])
        unit_length = int(take("<i4")[0])
        if unit_length:
            text(unit_length)
        time = float(take("<f8")[0]) if take("u1")[0] else None
        names = text(int(take("<i4")[0])).split()
        if len(names) != nfield:
            raise ValueError(f"{path}: {len(names)} column names for {nfield} columns")
        blocks = [take("<f8", int(take("<i4")[0])) for _ in range(int(take("<i4")[0]))]
        table = np.concatenate(blocks).reshape(natoms, nfield) if blocks else np.empty((0, nfield))
        snap = {"timestep": step, "time": time, "natoms": natoms, "box": box, "box_flags": flags,
                "columns": names}
        for k, name in enumerate(names):
            snap[name] = table[:, k].astype(np.int64) if name in _INTEGER_COLUMNS else table[:, k].copy()
        _sort_by_id(snap)
        snapshots.append(snap)
    return snapshots
