r"""Reading the contact lists that LIGGGHTS dumps with ``dump local``.

This module owns the second seam where SI enters :mod:`postproc`, beside
:mod:`postproc.dumps`: the per-contact files that a drumflow run writes with
``output.contacts`` (``dem_cases.deck.CONTACT_DUMPS``), or that any LIGGGHTS
or LAMMPS run writes with ``compute pair/gran/local`` or
``compute wall/gran/local`` and ``dump local``. Everything it returns is in
metres, newtons and time steps, in float64.

The layout of a ``dump local`` frame, as LIGGGHTS 3.8 writes it::

    ITEM: TIMESTEP
    92520
    ITEM: NUMBER OF ENTRIES
    588
    ITEM: BOX BOUNDS ff ff ff
    -0.0315 0.0315
    ...
    ITEM: ENTRIES c_pair_contacts[1] c_pair_contacts[2] ...
    <588 lines of values>

The header names the compute's columns only by number, so their meaning
comes from the deck: drumflow's ``scene.json`` lists them under
``derived.contact_dumps`` (read by :func:`contact_layout`), and
:data:`PAIR_COLUMNS` and :data:`WALL_COLUMNS` are the defaults. The facts
behind them were measured on LIGGGHTS 3.8 (``docs/stress.md``):

* ``pair/gran/local pos id force contactPoint``: the positions of grains 1
  and 2, their ids and a periodic flag, the contact force **on grain 1**
  (from grain 2), and the contact point;
* ``wall/gran/local pos id force``: the contact point on the wall, the
  grain's position, the mesh index, triangle and grain ids, and the force
  **of the wall on the grain**. (LIGGGHTS writes zeros for ``contactPoint``
  of wall contacts; the first three ``pos`` values are the contact point.)

Every frame is checked: the header items, the entry count against the lines,
the number of values per line against the columns, and that they are
finite. A failure raises :class:`~postproc.errors.DumpFormatError` naming
the file and the frame.

Example
-------
>>> from postproc.contacts import read_contacts  # doctest: +SKIP
>>> frames = read_contacts(["run/dumps"], kind="pair")  # doctest: +SKIP
>>> frames[0].force_si.shape  # doctest: +SKIP
(2413, 3)
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from drumflow_base.run_record import RunRecordError, read_scene
from postproc.errors import DumpFormatError

KINDS = ("pair", "wall")

#: Columns of drumflow's grain-grain contact dumps (``compute pair/gran/local pos id force contactPoint``).
PAIR_COLUMNS = ("x1", "y1", "z1", "x2", "y2", "z2", "id1", "id2", "periodic", "fx", "fy", "fz",
                "contact_x", "contact_y", "contact_z")
#: Columns of drumflow's end-wall contact dumps (``compute wall/gran/local pos id force``).
WALL_COLUMNS = ("contact_x", "contact_y", "contact_z", "x", "y", "z", "mesh", "triangle", "id", "fx", "fy", "fz")

DEFAULT_COLUMNS = {"pair": PAIR_COLUMNS, "wall": WALL_COLUMNS}
REQUIRED_COLUMNS = {
    "pair": ("x1", "y1", "z1", "x2", "y2", "z2", "fx", "fy", "fz"),
    "wall": ("x", "y", "z", "fx", "fy", "fz"),
}
#: File names taken as contact dumps of each kind when a directory is given.
FILE_PATTERNS = {"pair": "pair_contacts.*.local", "wall": "wall_contacts.*.local"}

_HEADER_ITEMS = ("TIMESTEP", "NUMBER OF ENTRIES", "BOX BOUNDS")


@dataclass(frozen=True)
class ContactFrame:
    """The contacts of one kind at one time step, in SI.

    Attributes
    ----------
    kind : {"pair", "wall"}
    step : int
    label : str
        ``'<path> frame <k> (step <n>)'``, for messages.
    box_lo_si, box_hi_si : ndarray of shape (3,)
        The box bounds in m.
    boundary : str
        The boundary flags, e.g. ``"ff ff pp"``.
    values : dict of str to ndarray
        Every column by name, shape (n_contacts,).
    """

    kind: str
    step: int
    label: str
    box_lo_si: np.ndarray = field(repr=False)
    box_hi_si: np.ndarray = field(repr=False)
    boundary: str
    values: dict = field(repr=False)

    @property
    def n_contacts(self) -> int:
        """Number of contacts in the frame."""
        return int(self.values["fx"].size)

    def _vector(self, names) -> np.ndarray:
        return np.column_stack([self.values[n] for n in names]) if self.n_contacts else np.zeros((0, 3))

    @property
    def force_si(self) -> np.ndarray:
        """Contact force in N, shape (n, 3): on grain 1 (pair) or on the grain (wall)."""
        return self._vector(("fx", "fy", "fz"))

    @property
    def position_si(self) -> np.ndarray:
        """Wall contacts: the grain's centre in m, shape (n, 3)."""
        return self._vector(("x", "y", "z"))

    @property
    def position_1_si(self) -> np.ndarray:
        """Pair contacts: the centre of grain 1 in m, shape (n, 3)."""
        return self._vector(("x1", "y1", "z1"))

    @property
    def position_2_si(self) -> np.ndarray:
        """Pair contacts: the centre of grain 2 in m, shape (n, 3)."""
        return self._vector(("x2", "y2", "z2"))

    @property
    def contact_point_si(self) -> np.ndarray:
        """The contact point in m, shape (n, 3).

        Without the columns: the midpoint of the centres (pair), or the
        grain's centre (wall).
        """
        names = ("contact_x", "contact_y", "contact_z")
        if all(n in self.values for n in names):
            return self._vector(names)
        if self.kind == "pair":
            return 0.5 * (self.position_1_si + self.position_2_si)
        return self.position_si

    def normal(self) -> np.ndarray:
        """Unit contact normals, shape (n, 3): along the branch (pair), or from the contact point to the grain (wall)."""
        vector = self.branch_si() if self.kind == "pair" else self.position_si - self.contact_point_si
        length = np.linalg.norm(vector, axis=1)
        if np.any(length <= 0):
            raise DumpFormatError(f"{self.label}: a contact whose normal has zero length")
        return vector / length[:, None]

    def coulomb_limited_force_si(self, friction: float) -> np.ndarray:
        r"""The contact forces with their tangential part limited to the Coulomb cone, in N, shape (n, 3).

        :math:`\mathbf f_t \leftarrow \mathbf f_t \min(1, \mu |f_n| / |\mathbf f_t|)`.
        LIGGGHTS 3.8 evaluates the listed forces anew when it writes them,
        without updating the tangential history; a contact that slid in the
        time step then reads as sticking and gets the tangential damping
        :math:`-\gamma_t v_t` on top of its Coulomb force. Limiting the
        listed force to the cone gives back the force that acted: on a
        real drum the per-grain sums then match LIGGGHTS' own total force
        to 0.01 of a grain's weight, against 0.1 unlimited
        (``docs/stress.md``).

        Parameters
        ----------
        friction : float
            The sliding friction coefficient of the contacts (``friction.particle_particle``
            for pairs, ``friction.particle_end_wall`` for the end walls).
        """
        if not (isinstance(friction, (int, float)) and np.isfinite(friction) and friction >= 0):
            raise ValueError(f"friction={friction!r} must be a number >= 0")
        force = self.force_si
        if self.n_contacts == 0:
            return force
        normal = self.normal()
        fn = np.einsum("ij,ij->i", force, normal)
        tangential = force - fn[:, None] * normal
        magnitude = np.linalg.norm(tangential, axis=1)
        cap = friction * np.abs(fn)
        scale = np.where(magnitude > cap, cap / np.where(magnitude > 0, magnitude, 1.0), 1.0)
        return fn[:, None] * normal + tangential * scale[:, None]

    def branch_si(self) -> np.ndarray:
        r"""Pair contacts: the branch vector :math:`\mathbf x_1 - \mathbf x_2` in m, shape (n, 3).

        Across a periodic boundary (flag ``periodic`` set, or an axis with
        ``p`` boundaries on which the centres lie more than half the box
        apart) the nearest image is taken.
        """
        if self.kind != "pair":
            raise DumpFormatError(f"{self.label}: branch vectors exist only for pair contacts")
        branch = self.position_1_si - self.position_2_si
        length = self.box_hi_si - self.box_lo_si
        flags = self.boundary.split()
        for axis in range(3):
            if axis < len(flags) and flags[axis].startswith("p") and length[axis] > 0:
                branch[:, axis] -= length[axis] * np.round(branch[:, axis] / length[axis])
        return branch


def contact_files(paths: Sequence[str | Path], kind: str) -> list[Path]:
    """The contact dumps of `kind` among files and directories, sorted by the step in their names.

    A directory stands for the files in it named as :data:`FILE_PATTERNS`
    says (``pair_contacts.*.local`` or ``wall_contacts.*.local``).

    Raises
    ------
    DumpFormatError
        If a path does not exist, or no file of that kind is found.
    """
    _check_kind(kind)
    out: list[Path] = []
    for raw in paths:
        path = Path(raw)
        if path.is_dir():
            out.extend(path.glob(FILE_PATTERNS[kind]))
        elif path.is_file():
            out.append(path)
        else:
            raise DumpFormatError(f"{path}: no such contact dump file or directory")
    if not out:
        where = ", ".join(str(p) for p in paths) or "(no paths)"
        raise DumpFormatError(f"{where}: no {kind} contact dumps ({FILE_PATTERNS[kind]}); "
                              "was the run rendered with output.contacts: true?")
    return sorted(out, key=lambda p: (_last_integer(p.name), p.name))


def contact_layout(scene_json: str | Path) -> dict | None:
    """The ``derived.contact_dumps`` block of a drumflow ``scene.json`` (or its run folder), or None.

    Read by :func:`drumflow_base.run_record.read_scene`.

    Raises
    ------
    DumpFormatError
        If the file is missing, is not JSON, or its block is not an object.
    """
    try:
        return read_scene(scene_json).contact_dumps
    except RunRecordError as exc:
        raise DumpFormatError(str(exc)) from None


def read_contact_dump(path: str | Path, kind: str, columns: Sequence[str] | None = None) -> list[ContactFrame]:
    """Read every frame of one contact dump file.

    Parameters
    ----------
    path : path-like
        A text ``dump local`` file.
    kind : {"pair", "wall"}
    columns : sequence of str, optional
        The names of the values on each line; default :data:`DEFAULT_COLUMNS`.

    Returns
    -------
    list of ContactFrame
        In file order.

    Raises
    ------
    DumpFormatError
        Naming the file and frame: empty, truncated, a header item missing,
        the wrong number of values, a value that is not a finite number, or
        columns that lack what `kind` needs.
    """
    _check_kind(kind)
    columns = tuple(columns) if columns is not None else DEFAULT_COLUMNS[kind]
    missing = [c for c in REQUIRED_COLUMNS[kind] if c not in columns]
    if missing:
        raise DumpFormatError(f"{path}: the {kind} contact columns {list(columns)} lack {', '.join(missing)}")
    path = Path(path)
    try:
        lines = path.read_text(errors="replace").splitlines()
    except OSError as exc:
        raise DumpFormatError(f"{path}: cannot read contact dump: {exc.strerror or exc}") from None
    if not any(line.strip() for line in lines):
        raise DumpFormatError(f"{path}: empty contact dump, no frames")
    frames: list[ContactFrame] = []
    pos, n = 0, len(lines)
    while pos < n:
        if not lines[pos].strip():
            pos += 1
            continue
        where = f"{path} frame {len(frames)}"
        items: dict[str, list[str]] = {}
        entry_names = None
        while pos < n:
            line = lines[pos].strip()
            pos += 1
            if not line.startswith("ITEM:"):
                raise DumpFormatError(f"{where}: malformed header line {line[:60]!r}")
            name = line[5:].strip()
            if name.startswith("ENTRIES"):
                entry_names = name.split()[1:]
                break
            key = "BOX BOUNDS" if name.startswith("BOX BOUNDS") else name
            if key not in _HEADER_ITEMS:
                raise DumpFormatError(f"{where}: unknown header item 'ITEM: {name}' (not a dump local file?)")
            count = 3 if key == "BOX BOUNDS" else 1
            if pos + count > n:
                raise DumpFormatError(f"{where}: truncated header (file ends inside 'ITEM: {name}')")
            items[key] = [name[len("BOX BOUNDS"):].strip()] if key == "BOX BOUNDS" else []
            items[key] += [ln.strip() for ln in lines[pos:pos + count]]
            pos += count
        if entry_names is None:
            raise DumpFormatError(f"{where}: truncated header (no 'ITEM: ENTRIES' line)")
        for required in _HEADER_ITEMS:
            if required not in items:
                raise DumpFormatError(f"{where}: header has no 'ITEM: {required}'")
        try:
            step = int(items["TIMESTEP"][0])
            count = int(items["NUMBER OF ENTRIES"][0])
            bounds = np.array([[float(v) for v in ln.split()[:2]] for ln in items["BOX BOUNDS"][1:]])
        except ValueError as exc:
            raise DumpFormatError(f"{where}: unreadable header value ({exc})") from None
        label = f"{path} frame {len(frames)} (step {step})"
        if count < 0 or bounds.shape != (3, 2):
            raise DumpFormatError(f"{label}: malformed header (entries {count}, box {bounds.tolist()})")
        if len(entry_names) != len(columns):
            raise DumpFormatError(f"{label}: {len(entry_names)} columns in the file, but {len(columns)} names"
                                  f" given ({', '.join(columns)})")
        body = lines[pos:pos + count]
        if len(body) < count or any(line.startswith("ITEM:") for line in body):
            got = next((k for k, line in enumerate(body) if line.startswith("ITEM:")), len(body))
            raise DumpFormatError(f"{label}: truncated, {got} of {count} entry lines")
        pos += count
        try:
            flat = np.array(" ".join(body).split(), dtype=np.float64)
        except ValueError as exc:
            raise DumpFormatError(f"{label}: a value is not a number ({exc})") from None
        if flat.size != count * len(columns):
            bad = next((k for k, line in enumerate(body) if len(line.split()) != len(columns)), 0)
            raise DumpFormatError(f"{label}: entry line {bad} holds {len(body[bad].split())} values,"
                                  f" {len(columns)} expected")
        if not np.all(np.isfinite(flat)):
            raise DumpFormatError(f"{label}: a value is not finite (nan or inf)")
        table = flat.reshape(count, len(columns))
        values = {name: table[:, k].copy() for k, name in enumerate(columns)}
        frames.append(ContactFrame(kind=kind, step=step, label=label, box_lo_si=bounds[:, 0].copy(),
                                   box_hi_si=bounds[:, 1].copy(), boundary=items["BOX BOUNDS"][0], values=values))
    return frames


def read_contacts(paths: Sequence[str | Path], kind: str, columns: Sequence[str] | None = None) -> list[ContactFrame]:
    """Read the contact dumps of `kind` among files and directories, in time-step order.

    Parameters
    ----------
    paths : sequence of path-like
        Files, or directories holding them (see :func:`contact_files`).
    kind : {"pair", "wall"}
    columns : sequence of str, optional
        Column names (default :data:`DEFAULT_COLUMNS`).

    Returns
    -------
    list of ContactFrame
        Sorted by step.

    Raises
    ------
    DumpFormatError
        For a bad file (see :func:`read_contact_dump`), or two frames at the
        same step.
    """
    frames = [f for path in contact_files(paths, kind) for f in read_contact_dump(path, kind, columns)]
    frames.sort(key=lambda f: f.step)
    for a, b in zip(frames, frames[1:], strict=False):
        if a.step == b.step:
            raise DumpFormatError(f"{b.label}: a second {kind} contact frame at step {b.step} (first: {a.label})")
    return frames


def _check_kind(kind: str) -> None:
    if kind not in KINDS:
        raise ValueError(f"kind={kind!r} must be one of {', '.join(KINDS)}")


def _last_integer(name: str) -> int:
    match = re.search(r"(\d+)(?!.*\d)", name)
    return int(match.group(1)) if match else -1
