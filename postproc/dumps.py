r"""Reading LIGGGHTS and LAMMPS particle dumps into SI frames.

This module owns the seam where SI enters :mod:`postproc`: everything it
returns is in metres, metres per second and time steps, in float64, with the
atoms sorted by id. Three readers give the same frames:

``"mdanalysis"``
    Text ``dump custom`` files through :mod:`MDAnalysis` (``LAMMPSDUMP``).
    Its pitfalls are handled here: it shifts positions by the box's lower
    corner (undone from the box bounds that :func:`scan_dump` reads in each
    frame's header), it converts no units (the values are SI, although
    MDAnalysis labels them angstrom), it returns float32 (converted to
    float64), and it refuses a changing atom count (checked first, with the
    file and frame named).
``"pandas"``
    The same text files parsed by pandas' C reader, about 6x faster.
``"binary"``
    Binary dumps (a file name ending in ``.bin``) in the standard LAMMPS
    layout, read with numpy. The old layout, written by LIGGGHTS 3.8, has no
    column names, so they must be given (drumflow's scene.json lists them).
    The newer LAMMPS layout (from 29Oct2020, with a ``DUMPCUSTOM`` magic
    string) carries them.

Every frame is checked before it is used: the header structure, the box
bounds (finite, lo <= hi), the atom count (constant over the whole
sequence), the required columns (``id``, ``x y z``, ``vx vy vz``, and
``radius`` or ``diameter``), the number of values, that they are finite,
that ids are integers, and that no value is impossible for a grain of this
box (more than a box length outside it, a radius larger than it, or faster
than light: a corrupt value rather than physics). A failure raises
:class:`~postproc.errors.DumpFormatError` naming the file and the frame.

Example
-------
>>> from postproc.dumps import read_dumps  # doctest: +SKIP
>>> for frame in read_dumps(["drum.1000.lammpsdump", "drum.2000.lammpsdump"]):
...     print(frame.step, frame.positions_si.shape)  # doctest: +SKIP
"""

from __future__ import annotations

import contextlib
import io
import re
import struct
import warnings
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from postproc.errors import DumpFormatError

#: The columns of the dumps that drumflow's own runs write.
DRUMFLOW_COLUMNS = ("id", "type", "x", "y", "z", "vx", "vy", "vz", "radius")

#: The reader paths; ``"auto"`` picks ``"binary"`` for ``.bin`` files and ``"mdanalysis"`` otherwise.
READERS = ("auto", "mdanalysis", "pandas", "binary")

#: File-name endings taken as dumps when a directory is given.
DUMP_SUFFIXES_TEXT = (".lammpsdump", ".dump", ".lammpstrj", ".txt")
DUMP_SUFFIXES_BINARY = (".bin",)

_BOUNDARY_CODES = {0: "p", 1: "f", 2: "s", 3: "m"}
_TEXT_ITEM_LINES = {"TIMESTEP": 1, "NUMBER OF ATOMS": 1, "UNITS": 1, "TIME": 1}


@dataclass(frozen=True)
class FrameHeader:
    """Where one frame sits in a dump file and what its header says.

    Attributes
    ----------
    path : Path
        The dump file.
    frame_in_file : int
        Index of the frame within its file, from 0.
    step : int
        The LAMMPS time step of the frame.
    natoms : int
        Number of atoms.
    box_lo_si, box_hi_si : tuple of float
        The box bounds in m.
    boundary : str
        The boundary flags, e.g. ``"ff ff pp"``.
    columns : tuple of str
        The per-atom columns, in file order.
    kind : {"text", "binary"}
        The file layout.
    data_start, data_stop : int
        Byte range of the atom data (text), or of the whole frame (binary).
    chunks : tuple of (int, int)
        For binary frames, (byte offset, number of doubles) of each chunk.
    has_units_items : bool
        Whether the text header carries ``ITEM: UNITS`` or ``ITEM: TIME``,
        which MDAnalysis 2.11 cannot read.
    """

    path: Path
    frame_in_file: int
    step: int
    natoms: int
    box_lo_si: tuple[float, float, float]
    box_hi_si: tuple[float, float, float]
    boundary: str
    columns: tuple[str, ...]
    kind: str
    data_start: int
    data_stop: int
    chunks: tuple[tuple[int, int], ...] = ()
    has_units_items: bool = False

    @property
    def label(self) -> str:
        """``'<path> frame <k> (step <n>)'``, for messages."""
        return f"{self.path} frame {self.frame_in_file} (step {self.step})"


@dataclass(frozen=True)
class DumpFrame:
    """One frame of a dump, in SI and float64, atoms sorted by id.

    Attributes
    ----------
    header : FrameHeader
        Where the frame came from.
    index : int
        Position of the frame in the whole sequence that was read, from 0.
    ids : ndarray of shape (n,), int64
        Atom ids, ascending.
    positions_si : ndarray of shape (n, 3)
        Positions in m, in the simulation's own coordinates (not shifted).
    velocities_si : ndarray of shape (n, 3)
        Velocities in m/s.
    radii_si : ndarray of shape (n,)
        Grain radii in m.
    """

    header: FrameHeader
    index: int
    ids: np.ndarray = field(repr=False)
    positions_si: np.ndarray = field(repr=False)
    velocities_si: np.ndarray = field(repr=False)
    radii_si: np.ndarray = field(repr=False)

    @property
    def step(self) -> int:
        """The frame's time step."""
        return self.header.step

    @property
    def label(self) -> str:
        """The file and frame, for messages."""
        return self.header.label

    @property
    def n_atoms(self) -> int:
        """Number of atoms."""
        return int(self.ids.size)


# --------------------------------------------------------------------------
# Finding and scanning files


def _check_box(where: str, lo, hi) -> None:
    """Box bounds must be finite, with lo <= hi on each axis."""
    if not all(np.isfinite(v) for v in (*lo, *hi)) or any(a > b for a, b in zip(lo, hi)):
        bounds = ", ".join(f"[{a!r}, {b!r}]" for a, b in zip(lo, hi))
        msg = f"{where}: corrupt box bounds {bounds} (each axis needs finite lo <= hi)"
        raise DumpFormatError(msg)


def _first_integer(name: str) -> int:
    match = re.search(r"(\d+)(?!.*\d)", name)
    return int(match.group(1)) if match else -1


def expand_dump_paths(paths: Sequence[str | Path], prefer: str | None = None) -> list[Path]:
    """Turn files and directories into a list of dump files.

    A directory stands for the dumps inside it: the ``.bin`` files if there
    are any (they are faster to read and keep full precision) unless
    ``prefer="text"``, otherwise the text dumps (``.lammpsdump``, ``.dump``,
    ``.lammpstrj``, ``.txt``). Files are returned in the order given; the
    readers sort frames by time step.

    Parameters
    ----------
    paths : sequence of path-like
        Dump files or directories holding them.
    prefer : {"text", "binary"} or None
        Which kind to take from a directory holding both.

    Returns
    -------
    list of Path

    Raises
    ------
    DumpFormatError
        If a path does not exist, or a directory holds no dumps.
    """
    if prefer not in (None, "text", "binary"):
        msg = f"prefer={prefer!r} must be None, 'text' or 'binary'"
        raise ValueError(msg)
    if len(paths) == 0:
        raise DumpFormatError("no dump files given")
    out: list[Path] = []
    for raw in paths:
        path = Path(raw)
        if path.is_dir():
            text = [p for p in path.iterdir() if p.is_file() and p.suffix in DUMP_SUFFIXES_TEXT]
            binary = [p for p in path.iterdir() if p.is_file() and p.suffix in DUMP_SUFFIXES_BINARY]
            chosen = binary if (binary and prefer != "text") or not text else text
            if prefer == "binary" and binary:
                chosen = binary
            if not chosen:
                msg = f"{path}: directory holds no dump files (*.lammpsdump, *.dump, *.bin)"
                raise DumpFormatError(msg)
            out.extend(sorted(chosen, key=lambda p: (_first_integer(p.name), p.name)))
        elif path.is_file():
            out.append(path)
        else:
            msg = f"{path}: no such dump file or directory"
            raise DumpFormatError(msg)
    return out


def dump_kind(path: str | Path) -> str:
    """``"binary"`` for a ``.bin`` file, else ``"text"``."""
    return "binary" if Path(path).suffix in DUMP_SUFFIXES_BINARY else "text"


def scan_dump(path: str | Path, columns: Sequence[str] | None = None) -> list[FrameHeader]:
    """Read and check the frame headers of one dump file.

    Parameters
    ----------
    path : path-like
        A text dump, or a binary dump (name ending in ``.bin``).
    columns : sequence of str, optional
        Column names for old-layout binary dumps, which carry none.
        Defaults to :data:`DRUMFLOW_COLUMNS`.

    Returns
    -------
    list of FrameHeader
        One per frame, in file order.

    Raises
    ------
    DumpFormatError
        If the file is empty, truncated or malformed; the message names the
        file and frame.
    """
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as exc:
        msg = f"{path}: cannot read dump file: {exc.strerror or exc}"
        raise DumpFormatError(msg) from exc
    if not data.strip():
        msg = f"{path}: empty dump file, no frames"
        raise DumpFormatError(msg)
    if dump_kind(path) == "binary":
        return _scan_binary(path, data, columns)
    return _scan_text(path, data)


def _scan_text(path: Path, data: bytes) -> list[FrameHeader]:
    headers: list[FrameHeader] = []
    pos = 0
    size = len(data)
    while pos < size:
        # Skip blank lines between frames.
        while pos < size and data[pos : pos + 1] in (b"\n", b"\r", b" ", b"\t"):
            pos += 1
        if pos >= size:
            break
        k = len(headers)
        items: dict[str, list[bytes]] = {}
        has_units = False
        where = f"{path} frame {k}"
        while True:
            eol = data.find(b"\n", pos)
            if eol < 0:
                msg = f"{where}: truncated header (file ends inside it)"
                raise DumpFormatError(msg)
            line = data[pos:eol].strip()
            pos = eol + 1
            if not line.startswith(b"ITEM:"):
                if not headers and not items:
                    msg = f"{path}: not a LAMMPS text dump (first line is not 'ITEM: ...')"
                else:
                    msg = f"{where}: malformed header line {line[:60]!r}"
                raise DumpFormatError(msg)
            name = line[5:].strip().decode("ascii", "replace")
            if name.startswith("ATOMS"):
                atom_columns = tuple(name.split()[1:])
                break
            if name.startswith("BOX BOUNDS"):
                nlines = 3
                key = "BOX BOUNDS"
                items["BOUNDARY"] = [name[len("BOX BOUNDS") :].strip().encode()]
            elif name in _TEXT_ITEM_LINES:
                nlines = _TEXT_ITEM_LINES[name]
                key = name
                has_units = has_units or name in ("UNITS", "TIME")
            else:
                msg = f"{where}: unknown header item {'ITEM: ' + name!r}"
                raise DumpFormatError(msg)
            lines = []
            for _ in range(nlines):
                eol = data.find(b"\n", pos)
                if eol < 0:
                    msg = f"{where}: truncated header (file ends inside 'ITEM: {name}')"
                    raise DumpFormatError(msg)
                lines.append(data[pos:eol].strip())
                pos = eol + 1
            items[key] = lines
        for required in ("TIMESTEP", "NUMBER OF ATOMS", "BOX BOUNDS"):
            if required not in items:
                msg = f"{where}: header has no 'ITEM: {required}'"
                raise DumpFormatError(msg)
        try:
            step = int(items["TIMESTEP"][0])
            natoms = int(items["NUMBER OF ATOMS"][0])
            bounds = [[float(v) for v in ln.split()] for ln in items["BOX BOUNDS"]]
        except ValueError as exc:
            msg = f"{where}: unreadable header value ({exc})"
            raise DumpFormatError(msg) from exc
        where = f"{path} frame {k} (step {step})"
        if any(len(b) != 2 for b in bounds):
            msg = f"{where}: triclinic or malformed box bounds are not supported (an orthogonal box is needed)"
            raise DumpFormatError(msg)
        _check_box(where, [b[0] for b in bounds], [b[1] for b in bounds])
        if natoms < 0:
            msg = f"{where}: negative atom count {natoms}"
            raise DumpFormatError(msg)
        # The atom lines run to the next 'ITEM:' or to the end of the file.
        nxt = data.find(b"\nITEM:", pos - 1)
        stop = size if nxt < 0 else nxt + 1
        block = data[pos:stop]
        body = block.rstrip()
        nlines = body.count(b"\n") + 1 if body else 0
        if nlines < natoms:
            msg = f"{where}: truncated, {nlines} of {natoms} atom lines"
            raise DumpFormatError(msg)
        if nlines > natoms:
            msg = f"{where}: {nlines} atom lines but NUMBER OF ATOMS says {natoms}"
            raise DumpFormatError(msg)
        if natoms > 0:
            last = block.rstrip().rsplit(b"\n", 1)[-1].split()
            if len(last) != len(atom_columns):
                msg = (
                    f"{where}: truncated or corrupt, last atom line has {len(last)} values "
                    f"for {len(atom_columns)} columns"
                )
                raise DumpFormatError(msg)
        boundary = items["BOUNDARY"][0].decode("ascii", "replace")
        headers.append(
            FrameHeader(
                path=path,
                frame_in_file=k,
                step=step,
                natoms=natoms,
                box_lo_si=tuple(b[0] for b in bounds),
                box_hi_si=tuple(b[1] for b in bounds),
                boundary=boundary,
                columns=atom_columns,
                kind="text",
                data_start=pos,
                data_stop=stop,
                has_units_items=has_units,
            )
        )
        pos = stop
    return headers


def _scan_binary(path: Path, data: bytes, columns: Sequence[str] | None) -> list[FrameHeader]:
    headers: list[FrameHeader] = []
    pos = 0
    size = len(data)

    def take(fmt: str, where: str) -> tuple:
        nonlocal pos
        n = struct.calcsize(fmt)
        if pos + n > size:
            msg = f"{where}: truncated binary dump (file ends inside a frame header)"
            raise DumpFormatError(msg)
        out = struct.unpack_from(fmt, data, pos)
        pos += n
        return out

    while pos < size:
        k = len(headers)
        start = pos
        where = f"{path} frame {k}"
        (step,) = take("<q", where)
        file_columns: tuple[str, ...] | None = None
        revision = 1
        magic = b""
        if step < 0:
            magic_len = -step
            if magic_len > 64:
                msg = f"{where}: not a LAMMPS binary dump (bad magic-string length {magic_len})"
                raise DumpFormatError(msg)
            (magic,) = take(f"<{magic_len}s", where)
            _endian, revision = take("<ii", where)
            (step,) = take("<q", where)
        natoms, triclinic = take("<qi", where)
        where = f"{path} frame {k} (step {step})"
        boundary_codes = take("<6i", where)
        box = take("<6d", where)
        if triclinic not in (0, 1) or natoms < 0 or any(b not in _BOUNDARY_CODES for b in boundary_codes):
            msg = f"{where}: not a LAMMPS binary dump, or corrupt (natoms={natoms}, triclinic={triclinic})"
            raise DumpFormatError(msg)
        if triclinic:
            msg = f"{where}: triclinic boxes are not supported (an orthogonal box is needed)"
            raise DumpFormatError(msg)
        _check_box(where, box[0::2], box[1::2])
        (size_one,) = take("<i", where)
        if magic and revision > 1:
            (ulen,) = take("<i", where)
            if ulen > 0:
                take(f"<{ulen}s", where)
            (flag,) = take("<b", where)
            if flag:
                take("<d", where)
            (clen,) = take("<i", where)
            if clen < 0:
                msg = f"{where}: corrupt binary dump (column-name length {clen})"
                raise DumpFormatError(msg)
            (colbytes,) = take(f"<{clen}s", where)
            file_columns = tuple(colbytes.decode("ascii", "replace").split())
        (nchunk,) = take("<i", where)
        if nchunk < 0 or nchunk > 1_000_000:
            msg = f"{where}: corrupt binary dump (chunk count {nchunk})"
            raise DumpFormatError(msg)
        chunks = []
        total = 0
        for _ in range(nchunk):
            (n,) = take("<i", where)
            if n < 0 or pos + 8 * n > size:
                msg = f"{where}: truncated binary dump (a data chunk of {n} values runs past the end)"
                raise DumpFormatError(msg)
            chunks.append((pos, n))
            pos += 8 * n
            total += n
        if total != natoms * size_one:
            msg = f"{where}: corrupt binary dump, {total} values for {natoms} atoms x {size_one} columns"
            raise DumpFormatError(msg)
        cols = file_columns or tuple(columns or DRUMFLOW_COLUMNS)
        if len(cols) != size_one:
            msg = (
                f"{where}: the frame has {size_one} columns but {len(cols)} column names were given "
                f"({' '.join(cols)}); pass the dump's columns (--columns or scene.json dump_columns)"
            )
            raise DumpFormatError(msg)
        flags = [_BOUNDARY_CODES[b] for b in boundary_codes]
        headers.append(
            FrameHeader(
                path=path,
                frame_in_file=k,
                step=int(step),
                natoms=int(natoms),
                box_lo_si=(box[0], box[2], box[4]),
                box_hi_si=(box[1], box[3], box[5]),
                boundary=" ".join(flags[i] + flags[i + 1] for i in (0, 2, 4)),
                columns=cols,
                kind="binary",
                data_start=start,
                data_stop=pos,
                chunks=tuple(chunks),
            )
        )
    return headers


# --------------------------------------------------------------------------
# Checking a sequence


def _column_indices(header: FrameHeader) -> tuple[int, list[int], list[int], int, float]:
    cols = {name: i for i, name in enumerate(header.columns)}
    if "id" not in cols:
        msg = f"{header.label}: dump has no 'id' column (columns: {' '.join(header.columns)})"
        raise DumpFormatError(msg)
    if not all(c in cols for c in ("x", "y", "z")):
        msg = (
            f"{header.label}: dump has no unscaled positions 'x y z' "
            f"(columns: {' '.join(header.columns)}); dump them with 'dump custom ... x y z'"
        )
        raise DumpFormatError(msg)
    if not all(c in cols for c in ("vx", "vy", "vz")):
        msg = f"{header.label}: dump has no velocities 'vx vy vz' (columns: {' '.join(header.columns)})"
        raise DumpFormatError(msg)
    if "radius" in cols:
        radius_col, radius_scale = cols["radius"], 1.0
    elif "diameter" in cols:
        radius_col, radius_scale = cols["diameter"], 0.5
    else:
        msg = f"{header.label}: dump has no 'radius' or 'diameter' column (columns: {' '.join(header.columns)})"
        raise DumpFormatError(msg)
    return (
        cols["id"],
        [cols["x"], cols["y"], cols["z"]],
        [cols["vx"], cols["vy"], cols["vz"]],
        radius_col,
        radius_scale,
    )


def scan_dumps(paths: Sequence[str | Path], columns: Sequence[str] | None = None) -> list[FrameHeader]:
    """Scan several dump files and return their frames in time-step order.

    Checks that every frame has the required columns, that the atom count
    never changes, and that no time step appears twice.

    Parameters
    ----------
    paths : sequence of path-like
        Dump files (see :func:`expand_dump_paths` for directories).
    columns : sequence of str, optional
        Column names for old-layout binary dumps.

    Returns
    -------
    list of FrameHeader

    Raises
    ------
    DumpFormatError
    """
    headers: list[FrameHeader] = []
    for path in paths:
        headers.extend(scan_dump(path, columns))
    if not headers:
        raise DumpFormatError("no frames in the dump files given")
    headers.sort(key=lambda h: h.step)
    first = headers[0]
    for h in headers:
        _column_indices(h)
        if h.natoms != first.natoms:
            msg = (
                f"{h.label}: the atom count changed from {first.natoms} (in {first.label}) to {h.natoms}; "
                "dump only after filling, when the count is constant"
            )
            raise DumpFormatError(msg)
    for a, b in zip(headers, headers[1:]):
        if a.step == b.step:
            msg = f"{b.label}: time step {b.step} appears twice (also in {a.label})"
            raise DumpFormatError(msg)
    if first.natoms == 0:
        msg = f"{first.label}: the dump holds no atoms"
        raise DumpFormatError(msg)
    return headers


# --------------------------------------------------------------------------
# Readers


#: No grain moves faster than light: a faster one is a corrupt value (m/s).
_SPEED_LIMIT_SI = 299_792_458.0
#: Atom ids are exact in float64 below this.
_ID_LIMIT = 2.0**53


def _finish(header: FrameHeader, index: int, ids, positions, velocities, radii) -> DumpFrame:
    ids = np.asarray(ids, dtype=np.float64) if not np.issubdtype(np.asarray(ids).dtype, np.integer) else ids
    if ids.dtype.kind == "f":
        if not (np.all(np.isfinite(ids)) and np.all(np.abs(ids) < _ID_LIMIT) and np.all(ids == np.rint(ids))):
            msg = f"{header.label}: an atom id that is not an integer (a corrupt dump)"
            raise DumpFormatError(msg)
    ids = np.asarray(ids, dtype=np.int64)
    positions = np.asarray(positions, dtype=np.float64)
    velocities = np.asarray(velocities, dtype=np.float64)
    radii = np.asarray(radii, dtype=np.float64)
    if ids.size > 1 and np.any(ids[1:] < ids[:-1]):
        order = np.argsort(ids, kind="stable")
        ids, positions, velocities, radii = ids[order], positions[order], velocities[order], radii[order]
    if not (np.all(np.isfinite(positions)) and np.all(np.isfinite(velocities)) and np.all(np.isfinite(radii))):
        msg = f"{header.label}: non-finite position, velocity or radius (a blown-up run or a corrupt dump)"
        raise DumpFormatError(msg)
    if np.any(radii <= 0):
        msg = f"{header.label}: a grain radius is <= 0"
        raise DumpFormatError(msg)
    # Finite values that cannot be a grain of this box: one box length beyond it, or faster than light.
    lo, hi = np.asarray(header.box_lo_si), np.asarray(header.box_hi_si)
    reach = float(np.max(hi - lo))
    if positions.size and np.any((positions < lo - reach) | (positions > hi + reach)):
        msg = f"{header.label}: a grain lies more than the box size ({reach:.3g} m) outside the box (a corrupt dump)"
        raise DumpFormatError(msg)
    if np.any(radii > max(reach, 0.0)):
        msg = f"{header.label}: a grain radius exceeds the box size ({reach:.3g} m) (a corrupt dump)"
        raise DumpFormatError(msg)
    if np.any(np.abs(velocities) > _SPEED_LIMIT_SI):
        msg = f"{header.label}: a velocity beyond the speed of light (a blown-up run or a corrupt dump)"
        raise DumpFormatError(msg)
    if ids.size > 1 and np.any(ids[1:] == ids[:-1]):
        msg = f"{header.label}: duplicate atom ids"
        raise DumpFormatError(msg)
    return DumpFrame(header, index, ids, positions, velocities, radii)


def _table_to_frame(header: FrameHeader, index: int, table: np.ndarray) -> DumpFrame:
    id_col, pos_cols, vel_cols, radius_col, radius_scale = _column_indices(header)
    return _finish(
        header,
        index,
        table[:, id_col],
        table[:, pos_cols],
        table[:, vel_cols],
        table[:, radius_col] * radius_scale,
    )


def _read_pandas(header: FrameHeader, index: int, data: bytes) -> DumpFrame:
    block = data[header.data_start : header.data_stop]
    try:
        table = pd.read_csv(io.BytesIO(block), sep=r"\s+", header=None, engine="c", dtype=np.float64).to_numpy()
    except (ValueError, pd.errors.ParserError) as exc:
        msg = f"{header.label}: corrupt atom data ({str(exc).splitlines()[0][:120]})"
        raise DumpFormatError(msg) from exc
    if table.shape != (header.natoms, len(header.columns)):
        msg = (
            f"{header.label}: corrupt atom data, expected {header.natoms} lines of "
            f"{len(header.columns)} values (got {table.shape[0]} x {table.shape[1]})"
        )
        raise DumpFormatError(msg)
    if not np.all(np.isfinite(table)):
        msg = f"{header.label}: non-finite or missing value in the atom data (a blown-up run or a corrupt dump)"
        raise DumpFormatError(msg)
    return _table_to_frame(header, index, table)


def _read_binary(header: FrameHeader, index: int, data: bytes) -> DumpFrame:
    parts = [np.frombuffer(data, dtype="<f8", count=n, offset=off) for off, n in header.chunks]
    table = (np.concatenate(parts) if len(parts) != 1 else parts[0]).reshape(header.natoms, len(header.columns))
    return _table_to_frame(header, index, table)


def read_dumps(
    paths: Sequence[str | Path],
    reader: str = "auto",
    columns: Sequence[str] | None = None,
    headers: Sequence[FrameHeader] | None = None,
) -> Iterator[DumpFrame]:
    """Read dump frames one at a time, in time-step order.

    Parameters
    ----------
    paths : sequence of path-like
        Dump files or directories (see :func:`expand_dump_paths`).
    reader : {"auto", "mdanalysis", "pandas", "binary"}
        The reader path. ``"auto"`` uses ``"binary"`` for ``.bin`` files and
        ``"mdanalysis"`` for text dumps.
    columns : sequence of str, optional
        Column names for old-layout binary dumps; default
        :data:`DRUMFLOW_COLUMNS`.
    headers : sequence of FrameHeader, optional
        The result of :func:`scan_dumps` on the same files, to avoid
        scanning twice.

    Yields
    ------
    DumpFrame
        In SI units and float64.

    Raises
    ------
    DumpFormatError
        For a malformed dump, naming the file and frame.
    ValueError
        For an unknown `reader`.
    """
    if reader not in READERS:
        msg = f"reader={reader!r} must be one of {', '.join(READERS)}"
        raise ValueError(msg)
    files = expand_dump_paths(paths, prefer={"mdanalysis": "text", "pandas": "text", "binary": "binary"}.get(reader))
    if headers is None:
        headers = scan_dumps(files, columns)
    kinds = {h.kind for h in headers}
    if reader == "auto":
        reader = "binary" if kinds == {"binary"} else "mdanalysis"
    if reader == "binary" and kinds != {"binary"}:
        bad = next(h for h in headers if h.kind != "binary")
        msg = f"{bad.path}: reader 'binary' needs binary dumps (*.bin), this is a text dump"
        raise DumpFormatError(msg)
    if reader in ("mdanalysis", "pandas") and kinds != {"text"}:
        bad = next(h for h in headers if h.kind != "text")
        msg = f"{bad.path}: reader {reader!r} needs text dumps, this is a binary dump"
        raise DumpFormatError(msg)
    if reader == "mdanalysis":
        yield from _read_mdanalysis(headers)
        return
    cache: dict[Path, bytes] = {}
    for index, header in enumerate(headers):
        data = cache.get(header.path)
        if data is None:
            cache.clear()
            data = cache[header.path] = header.path.read_bytes()
        if reader == "binary":
            yield _read_binary(header, index, data)
        else:
            yield _read_pandas(header, index, data)


def _mdanalysis_kwargs(radius_column: str) -> dict:
    return dict(
        format="LAMMPSDUMP",
        lammps_coordinate_convention="unscaled",
        additional_columns=[radius_column],
        dt=1.0,
    )


@contextlib.contextmanager
def _mdanalysis_quiet():
    """MDAnalysis' warnings that say nothing drumflow uses is wrong."""
    with warnings.catch_warnings():
        # LIGGGHTS dumps carry no masses, so MDAnalysis guesses 1.0 and
        # says so. drumflow never uses MDAnalysis masses: it weights
        # grains by radius**3.
        warnings.filterwarnings("ignore", message="Guessed all Masses to 1.0", category=UserWarning)
        # Without a 'type' column MDAnalysis sets every type to 1; drumflow reads no types.
        warnings.filterwarnings("ignore", message="Set all atom types to 1", category=UserWarning)
        # A value beyond float32 becomes inf, which the checks of every frame refuse.
        warnings.filterwarnings("ignore", message="overflow encountered in cast", category=RuntimeWarning)
        yield


def _read_mdanalysis(headers: Sequence[FrameHeader]) -> Iterator[DumpFrame]:
    import MDAnalysis

    for h in headers:
        if h.has_units_items:
            msg = (
                f"{h.label}: the header has 'ITEM: UNITS' or 'ITEM: TIME', which MDAnalysis "
                "cannot read; use reader 'pandas' (--reader pandas)"
            )
            raise DumpFormatError(msg)
    radius_column = "radius" if "radius" in headers[0].columns else "diameter"
    for h in headers:
        if radius_column not in h.columns:
            msg = f"{h.label}: has no {radius_column!r} column, unlike {headers[0].label}"
            raise DumpFormatError(msg)
    # One reader per file, in time order, on the topology of the first file:
    # a file that MDAnalysis cannot read is then known exactly.
    groups: list[tuple[Path, list[FrameHeader]]] = []
    for h in headers:
        if groups and groups[-1][0] == h.path:
            groups[-1][1].append(h)
        elif any(path == h.path for path, _ in groups):
            msg = f"{h.label}: frames of this file interleave in time with another file's"
            raise DumpFormatError(msg)
        else:
            groups.append((h.path, [h]))
    kwargs = _mdanalysis_kwargs(radius_column)
    universe = None
    index = 0
    for path, file_headers in groups:
        try:
            with _mdanalysis_quiet():
                if universe is None:
                    universe = MDAnalysis.Universe(str(path), **kwargs)
                    ids = np.asarray(universe.atoms.ids, dtype=np.int64)
                else:
                    universe.load_new(str(path), **kwargs)
            n_frames = len(universe.trajectory)
        except (ValueError, IndexError, EOFError, OSError, KeyError, TypeError, OverflowError) as exc:
            msg = f"{file_headers[0].label}: MDAnalysis cannot read this dump ({str(exc).splitlines()[0][:160]})"
            raise DumpFormatError(msg) from exc
        if n_frames != len(file_headers):
            msg = f"{path}: MDAnalysis found {n_frames} frames where the headers list {len(file_headers)}"
            raise DumpFormatError(msg)
        trajectory = iter(universe.trajectory)
        for header in file_headers:
            try:
                with _mdanalysis_quiet():
                    ts = next(trajectory)
                positions = ts.positions.astype(np.float64) + np.asarray(header.box_lo_si)
                velocities = ts.velocities.astype(np.float64)
                radii = np.asarray(ts.data[radius_column], dtype=np.float64)
                if radius_column == "diameter":
                    radii = 0.5 * radii
                step = int(ts.data["step"])
            except (ValueError, IndexError, EOFError, KeyError, TypeError, OverflowError, StopIteration) as exc:
                msg = f"{header.label}: corrupt atom data ({str(exc).splitlines()[0][:160]})"
                raise DumpFormatError(msg) from exc
            if step != header.step:
                msg = f"{header.label}: MDAnalysis read step {step} here"
                raise DumpFormatError(msg)
            # MDAnalysis sorts atoms by id within each frame.
            yield _finish(header, index, ids, positions, velocities, radii)
            index += 1
        universe.trajectory.close()


# --------------------------------------------------------------------------
# Writers (for tests, fixtures and converting)


def _frame_table(ids, positions_si, velocities_si, radii_si, columns: Sequence[str], types=None) -> np.ndarray:
    n = len(ids)
    values = {
        "id": np.asarray(ids, dtype=np.float64),
        "type": np.ones(n) if types is None else np.asarray(types, dtype=np.float64),
        "x": positions_si[:, 0],
        "y": positions_si[:, 1],
        "z": positions_si[:, 2],
        "vx": velocities_si[:, 0],
        "vy": velocities_si[:, 1],
        "vz": velocities_si[:, 2],
        "radius": np.asarray(radii_si, dtype=np.float64),
        "diameter": 2.0 * np.asarray(radii_si, dtype=np.float64),
        "mass": np.asarray(radii_si, dtype=np.float64) ** 3,
    }
    try:
        return np.column_stack([values[c] for c in columns])
    except KeyError as exc:
        msg = f"cannot write column {exc.args[0]!r}; known: {', '.join(values)}"
        raise ValueError(msg) from None


def write_text_dump(
    path: str | Path,
    step: int,
    ids,
    positions_si,
    velocities_si,
    radii_si,
    box_lo_si,
    box_hi_si,
    boundary: str = "ff ff ff",
    columns: Sequence[str] = DRUMFLOW_COLUMNS,
    append: bool = False,
    digits: int = 6,
) -> None:
    """Write one frame in the LAMMPS ``dump custom`` text layout.

    Parameters
    ----------
    path : path-like
        Output file.
    step : int
        Time step.
    ids : array of shape (n,)
        Atom ids.
    positions_si, velocities_si : ndarray of shape (n, 3)
        In m and m/s.
    radii_si : ndarray of shape (n,)
        In m.
    box_lo_si, box_hi_si : sequence of 3 float
        Box bounds in m.
    boundary : str
        The boundary flags written in the header.
    columns : sequence of str
        Columns to write (``mass`` is written as radius**3, a stand-in).
    append : bool
        Append a frame to an existing file instead of replacing it.
    digits : int
        Significant digits (LIGGGHTS writes 6).
    """
    table = _frame_table(ids, positions_si, velocities_si, radii_si, columns)
    int_cols = [i for i, c in enumerate(columns) if c in ("id", "type")]
    fmt = ["%d" if i in int_cols else f"%.{digits}g" for i in range(len(columns))]
    with open(path, "a" if append else "w") as handle:
        handle.write(f"ITEM: TIMESTEP\n{int(step)}\nITEM: NUMBER OF ATOMS\n{len(ids)}\n")
        handle.write(f"ITEM: BOX BOUNDS {boundary}\n")
        for lo, hi in zip(box_lo_si, box_hi_si):
            handle.write(f"{lo:.16g} {hi:.16g}\n")
        handle.write("ITEM: ATOMS " + " ".join(columns) + " \n")
        np.savetxt(handle, table, fmt=fmt, delimiter=" ")


def write_binary_dump(
    path: str | Path,
    step: int,
    ids,
    positions_si,
    velocities_si,
    radii_si,
    box_lo_si,
    box_hi_si,
    boundary: str = "ff ff ff",
    columns: Sequence[str] = DRUMFLOW_COLUMNS,
    append: bool = False,
    new_layout: bool = False,
    nchunk: int = 1,
) -> None:
    """Write one frame in the LAMMPS binary dump layout.

    The old layout (``new_layout=False``) is what LIGGGHTS 3.8 writes: no
    column names. The new one is LAMMPS' layout from 29Oct2020 on (magic
    string ``DUMPCUSTOM``, revision 2, units ``si`` and the column names).

    Parameters
    ----------
    path, step, ids, positions_si, velocities_si, radii_si, box_lo_si, box_hi_si, boundary, columns, append
        As for :func:`write_text_dump`.
    new_layout : bool
        Write the newer self-describing layout.
    nchunk : int
        Split the atom data into this many chunks, as a parallel run does.
    """
    table = _frame_table(ids, positions_si, velocities_si, radii_si, columns)
    codes = {v: k for k, v in _BOUNDARY_CODES.items()}
    flags = boundary.replace(" ", "")
    out = bytearray()
    if new_layout:
        magic = b"DUMPCUSTOM"
        out += struct.pack("<q", -len(magic)) + magic + struct.pack("<ii", 1, 2)
    out += struct.pack("<qqi", int(step), len(ids), 0)
    out += struct.pack("<6i", *[codes[c] for c in flags])
    out += struct.pack("<6d", box_lo_si[0], box_hi_si[0], box_lo_si[1], box_hi_si[1], box_lo_si[2], box_hi_si[2])
    out += struct.pack("<i", len(columns))
    if new_layout:
        units = b"si"
        names = " ".join(columns).encode()
        out += struct.pack("<i", len(units)) + units + struct.pack("<b", 0)
        out += struct.pack("<i", len(names)) + names
    pieces = np.array_split(table, nchunk)
    out += struct.pack("<i", len(pieces))
    for piece in pieces:
        flat = np.ascontiguousarray(piece, dtype="<f8").ravel()
        out += struct.pack("<i", flat.size) + flat.tobytes()
    with open(path, "ab" if append else "wb") as handle:
        handle.write(out)
