"""Atomic file output: a file either appears whole or not at all.

A killed or failed step must never leave output that looks finished, so every
result file is written to a temporary sibling and renamed into place. A
file that cannot be written (a path under a regular file, a read-only or
full file system) is an :class:`OutputError`: one line naming the path and
the reason, and nothing left behind, not even the folders made for it.

Progress that goes to the terminal and to a log at once goes through a
:class:`Tee`.
"""

import errno
import hashlib
import json
import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any

from drumflow_base.errors import DrumflowError

_FULL = (errno.ENOSPC, errno.EDQUOT, errno.EFBIG, errno.EROFS, errno.EIO)
"""Errors of a write itself: the disk or the quota is full, or the file system refuses or fails."""


class OutputError(DrumflowError, OSError):
    """An output file cannot be written; an :class:`OSError` too, for code that catches those."""

    def __init__(self, path: str | os.PathLike, exc: OSError):
        super().__init__(exc.errno, exc.strerror or str(exc), str(path))

    def __str__(self) -> str:
        return f"{self.filename}: cannot write ({self.strerror})"


def check_output_path(path: str | os.PathLike) -> None:
    """Fail early, writing nothing, if `path` can clearly not be written.

    The nearest folder of `path` that exists must be a folder the process
    may write into, on a file system mounted for writing, and `path` itself
    must not be a folder. This does not promise that the write will succeed
    (the disk may fill, a pseudo file system such as /proc refuses new
    files), only that it is not hopeless; call it before long work whose
    result goes to `path`.

    Raises
    ------
    OutputError
        Naming `path` and what is in the way.
    """
    path = Path(path)
    if path.is_dir():
        raise OutputError(path, IsADirectoryError(errno.EISDIR, os.strerror(errno.EISDIR)))
    ancestor = path.parent
    while not ancestor.exists() and ancestor != ancestor.parent:
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise OutputError(path, NotADirectoryError(errno.ENOTDIR, f"{ancestor} is not a folder"))
    if os.statvfs(ancestor).f_flag & os.ST_RDONLY:
        raise OutputError(path, OSError(errno.EROFS, f"{ancestor} is on a read-only file system"))
    if not os.access(ancestor, os.W_OK | os.X_OK):
        raise OutputError(path, PermissionError(errno.EACCES, f"{ancestor} is not writable"))


def _make_parents(folder: Path) -> list[Path]:
    """Create `folder` and its missing parents; return those created, deepest first."""
    missing = []
    while not folder.exists() and folder != folder.parent:
        missing.append(folder)
        folder = folder.parent
    for made in reversed(missing):
        made.mkdir(exist_ok=True)
    return missing


def _remove_empty(folders: list[Path]) -> None:
    for folder in folders:
        try:
            folder.rmdir()
        except OSError:
            return


@contextmanager
def atomic_open(path: str | os.PathLike, mode: str = "w") -> Iterator[IO[Any]]:
    """Open a temporary file beside `path` and rename it to `path` on success.

    On any exception the temporary file is removed, `path` is untouched and
    the folders made for it are removed again.

    Parameters
    ----------
    path : path-like
        The final file name.
    mode : {"w", "wb"}
        Text or binary writing.

    Raises
    ------
    OutputError
        If the file cannot be made, written or renamed into place (a path
        under a regular file, a read-only file system, a full disk), or a
        write inside the block fails for want of space.
    """
    if mode not in ("w", "wb"):
        msg = f"mode={mode!r} must be 'w' or 'wb'"
        raise ValueError(msg)
    path = Path(path)
    try:
        made = _make_parents(path.parent)
    except OSError as exc:
        raise OutputError(path, exc) from None
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".part", dir=path.parent)
    except OSError as exc:
        _remove_empty(made)
        raise OutputError(path, exc) from None
    # mkstemp makes the file private (0600); give it the mode open() would.
    umask = os.umask(0)
    os.umask(umask)
    in_block = False
    try:
        os.fchmod(fd, 0o666 & ~umask)
        with os.fdopen(fd, mode) as handle:
            in_block = True
            yield handle
            in_block = False
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except BaseException as exc:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        _remove_empty(made)
        # Our own flush, fsync and rename fail only for the output's sake; the block's
        # errors only when they are those of a write (another file may have failed to open).
        if isinstance(exc, OSError) and not isinstance(exc, OutputError) and (not in_block or exc.errno in _FULL):
            raise OutputError(path, exc) from None
        raise


def write_json(path: str | os.PathLike, data: Any) -> None:
    """Write `data` as indented JSON to `path`, atomically."""
    with atomic_open(path) as handle:
        json.dump(data, handle, indent=2, sort_keys=False, allow_nan=False)
        handle.write("\n")


class Tee:
    """A text stream that writes to several streams, flushing each after every write.

    The workflow's DEM jobs show their progress (percentage done, time left)
    on the terminal and keep it in their log.

    Parameters
    ----------
    *streams : file-like
        Text streams with ``write`` and ``flush``.

    Examples
    --------
    >>> import io
    >>> terminal, log = io.StringIO(), io.StringIO()
    >>> Tee(terminal, log).write("smoke: 50% of 900 steps\\n")
    >>> terminal.getvalue() == log.getvalue() == "smoke: 50% of 900 steps\\n"
    True
    """

    def __init__(self, *streams):
        self.streams = streams

    def write(self, text: str) -> None:
        """Write `text` to every stream and flush each."""
        for stream in self.streams:
            stream.write(text)
            stream.flush()

    def flush(self) -> None:
        """Nothing to do: every write is flushed already."""


def file_sha256(path: str | os.PathLike) -> str:
    """The SHA-256 of a file's bytes, in hex, read in 1 MiB chunks.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     path = pathlib.Path(folder) / "x"
    ...     _ = path.write_bytes(b"abc")
    ...     file_sha256(path)[:16]
    'ba7816bf8f01cfea'
    """
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        while chunk := handle.read(1 << 20):
            digest.update(chunk)
    return digest.hexdigest()
