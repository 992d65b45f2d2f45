"""The profile table that :mod:`postproc` writes and :mod:`model` reads: its columns and its one reader.

A profile is a CSV of depth bins, one row per bin, whose leading columns are
:data:`PROFILE_COLUMNS` (more may follow them), with a JSON sidecar of the
same stem beside it (``profiles.csv`` and ``profiles.json``) that holds what
the bins share: the flow angle, the drum, the noise floor, the steady window.
Depth ``z`` is in grain diameters (0 at the free surface, negative into the
bed), velocities in sqrt(g d), temperature in g d.

:func:`read_profile_table` is the one strict reader: every consumer of a
profile (``python -m model fit``, the workflow's fits, ``python -m drumflow
judge``) reads it through here, so a malformed file gets the same one-line
message everywhere.
"""

import csv
import json
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from drumflow_base.errors import DrumflowError
from drumflow_base.io import atomic_open

__all__ = ["PROFILE_COLUMNS", "ProfileFormatError", "ProfileTable", "read_profile_table", "sidecar_path",
           "write_profile_table"]

PROFILE_COLUMNS = (
    "z",
    "velocity",
    "velocity_err",
    "volume_fraction",
    "volume_fraction_err",
    "temperature",
    "n_samples",
    "velocity_rel",
    "velocity_rel_err",
)
"""Leading columns of a profile CSV; more may follow them."""


class ProfileFormatError(DrumflowError):
    """A profile CSV or its sidecar JSON that cannot be read as documented."""


@dataclass(frozen=True)
class ProfileTable:
    """A profile CSV read and checked, with its sidecar.

    Attributes
    ----------
    path : Path
        The CSV.
    columns : dict of str to ndarray of shape (n_rows,)
        The columns asked for, as float64, every value finite.
    sidecar : dict
        The sidecar JSON (empty when there is none).
    sidecar_path : Path or None
        Where the sidecar was read from; None when there is none.
    """

    path: Path
    columns: dict = field(repr=False)
    sidecar: dict = field(repr=False)
    sidecar_path: Path | None

    def __getitem__(self, name: str) -> np.ndarray:
        return self.columns[name]

    @property
    def n_rows(self) -> int:
        """Number of depth bins."""
        return int(next(iter(self.columns.values())).size)

    def sidecar_number(self, key: str) -> float | None:
        """The sidecar's number `key`, or None when it is absent or null.

        Raises
        ------
        ProfileFormatError
            If the value is there but is not a finite number.
        """
        value = self.sidecar.get(key)
        if value is None:
            return None
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
            msg = f"{self.sidecar_path}: key {key!r} must be a finite number, got {value!r}"
            raise ProfileFormatError(msg)
        return float(value)


def sidecar_path(csv_path: str | Path) -> Path:
    """The sidecar JSON of a profile CSV: the same stem with ``.json``."""
    return Path(csv_path).with_suffix(".json")


def _refuse_constant(name: str):
    """json's hook for NaN, Infinity and -Infinity: refuse them."""
    msg = f"{name} is not a JSON number"
    raise ValueError(msg)


def _read_sidecar(path: Path, required: bool) -> tuple[dict, Path | None]:
    if not path.is_file():
        if required:
            msg = f"{path}: no such sidecar (postproc writes it beside the profile CSV)"
            raise ProfileFormatError(msg)
        return {}, None
    try:
        data = json.loads(path.read_text(), parse_constant=_refuse_constant)
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        msg = f"{path}: not readable as JSON ({exc})"
        raise ProfileFormatError(msg) from None
    except ValueError as exc:  # NaN or Infinity, which JSON does not have and postproc never writes
        msg = f"{path}: not strict JSON ({exc})"
        raise ProfileFormatError(msg) from None
    if not isinstance(data, dict):
        msg = f"{path}: expected a JSON object, got {type(data).__name__}"
        raise ProfileFormatError(msg)
    return data, path


def read_profile_table(path: str | Path, columns: Sequence[str] = PROFILE_COLUMNS, *,
                       require_sidecar: bool = False) -> ProfileTable:
    """Read `columns` of a profile CSV as float64 arrays, checking every value, and its sidecar.

    Parameters
    ----------
    path : path-like
        The profile CSV.
    columns : sequence of str
        The columns to read; ``z`` is always read. Other columns may be present.
    require_sidecar : bool
        Refuse a CSV without its sidecar JSON.

    Returns
    -------
    ProfileTable

    Raises
    ------
    ProfileFormatError
        Naming the file and the column (and line) at fault: a missing file or
        column, a row of the wrong length, a non-numeric, NaN or infinite
        value, no data rows, or a sidecar that is not a JSON object.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (folder / "p.csv").write_text("z,velocity_rel,velocity_rel_err\\n-0.25,0.5,0.01\\n-0.75,0.2,0.01\\n")
    >>> table = read_profile_table(folder / "p.csv", ["z", "velocity_rel", "velocity_rel_err"])
    >>> table["velocity_rel"].tolist(), table.sidecar_path
    ([0.5, 0.2], None)
    """
    path = Path(path)
    wanted = list(dict.fromkeys(["z", *columns]))
    if not path.is_file():
        msg = f"{path}: no such file"
        raise ProfileFormatError(msg)
    try:
        with path.open(newline="", encoding="utf-8") as handle:
            rows = list(csv.reader(handle, skipinitialspace=True))
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        msg = f"{path}: not a readable CSV ({type(exc).__name__}: {exc})"
        raise ProfileFormatError(msg) from None
    rows = [row for row in rows if row]
    if not rows:
        msg = f"{path}: empty file; expected a header with the columns {', '.join(PROFILE_COLUMNS)}"
        raise ProfileFormatError(msg)
    header = [name.strip() for name in rows[0]]
    missing = [name for name in wanted if name not in header]
    if missing:
        found = ", ".join(name if name.isprintable() else repr(name) for name in header)
        msg = f"{path}: missing column {missing[0]!r} (found: {found})"
        raise ProfileFormatError(msg)
    body = rows[1:]
    if not body:
        msg = f"{path}: a header and no data rows"
        raise ProfileFormatError(msg)
    index = {name: header.index(name) for name in wanted}
    out = {name: np.empty(len(body)) for name in wanted}
    for line, row in enumerate(body, start=2):
        if len(row) != len(header):
            msg = f"{path}: line {line} has {len(row)} fields, the header {len(header)}"
            raise ProfileFormatError(msg)
        for name, column in index.items():
            item = row[column].strip()
            try:
                value = float(item)
            except ValueError:
                msg = f"{path}: column {name!r} has a non-numeric value {item or '(empty)'!r} on line {line}"
                raise ProfileFormatError(msg) from None
            if not math.isfinite(value):
                msg = f"{path}: column {name!r} has {item!r} on line {line}; every value must be finite"
                raise ProfileFormatError(msg)
            out[name][line - 2] = value
    sidecar, where = _read_sidecar(sidecar_path(path), require_sidecar)
    return ProfileTable(path=path, columns=out, sidecar=sidecar, sidecar_path=where)


def write_profile_table(csv_path: str | Path, csv_text: str, sidecar_text: str) -> tuple[Path, Path]:
    """Write a profile CSV and its sidecar ``<stem>.json``, each atomically, the sidecar first.

    The sidecar is removed again if the CSV fails, so that a CSV on disk
    always has its sidecar.

    Parameters
    ----------
    csv_path : path-like
        The CSV; it must not end in ``.json``.
    csv_text, sidecar_text : str
        What each file holds.

    Returns
    -------
    (Path, Path)
        The CSV and JSON paths.

    Raises
    ------
    ProfileFormatError
        If `csv_path` ends in ``.json``.
    """
    csv_path = Path(csv_path)
    json_path = sidecar_path(csv_path)
    if json_path == csv_path:
        msg = f"{csv_path}: the output must not end in .json"
        raise ProfileFormatError(msg)
    with atomic_open(json_path) as handle:
        handle.write(sidecar_text)
    try:
        with atomic_open(csv_path) as handle:
            handle.write(csv_text)
    except BaseException:
        json_path.unlink(missing_ok=True)
        raise
    return csv_path, json_path
