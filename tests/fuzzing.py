"""Hypothesis strategies and checks shared by the readers' fuzz tests.

The readers (dumps, profile tables and their sidecars, scenes, campaign
configs) are fed valid files damaged three ways: the bytes truncated,
corrupted or spliced (:func:`damaged_bytes`), one whitespace- or
comma-separated field re-typed (:func:`retyped_fields`), and, for the
structured ones, one value of the parsed data replaced by a value of another
type (:func:`retyped_value`). Whatever comes in, a reader must either read it
or raise a :class:`~drumflow_base.errors.DrumflowError`; a command line must
then exit 2 with one line on stderr and write nothing
(:func:`run_in_process`, :func:`assert_refused`).

Every fuzz test is bounded (:data:`FUZZ`: 60 examples, no deadline), so that
it adds seconds to ``make test``; ``DRUMFLOW_FUZZ_EXAMPLES=2000`` in the
environment searches deeper.
"""

import contextlib
import io
import os
import re
from pathlib import Path

from hypothesis import HealthCheck, settings
from hypothesis import strategies as st

EXAMPLES = int(os.environ.get("DRUMFLOW_FUZZ_EXAMPLES", "60"))
"""Examples per fuzz test: 60, or ``DRUMFLOW_FUZZ_EXAMPLES``."""

FUZZ = settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.too_slow],
                print_blob=True)
"""The bound of every fuzz test: :data:`EXAMPLES` examples, no per-example deadline."""

ODD_TOKENS = ("nan", "NaN", "inf", "-inf", "1e999", "-1e999", "", "abc", "0x1F", "1,5", "--1", "1e", "True", "null",
              "9" * 40, "-0", "0", "\x00", "\xff", "é", "1 2", "a\x0bb", "a\x1cb", "a\u2028b", "a\rb", "a\x85b")
"""Field values of the wrong type or out of every range: non-finite, overflowing, empty, not a number, and
characters that end a line for Python's ``str.splitlines`` (a message quoting them raw is no longer one line)."""


@st.composite
def damaged_bytes(draw, data: bytes, hot: int | None = None):
    """`data` with 1 to 3 damages: truncated, bytes overwritten, inserted, deleted or a slice repeated.

    Parameters
    ----------
    data : bytes
        A valid file.
    hot : int, optional
        Damage lands in the first `hot` bytes half of the time (where the
        headers are), else anywhere.
    """
    out = bytearray(data)
    for _ in range(draw(st.integers(1, 3))):
        n = len(out)
        if n == 0:
            break
        limit = min(n, hot) if hot and draw(st.booleans()) else n
        at = draw(st.integers(0, limit - 1))
        kind = draw(st.sampled_from(("truncate", "overwrite", "insert", "delete", "repeat")))
        if kind == "truncate":
            del out[at:]
        elif kind == "overwrite":
            chunk = draw(st.binary(min_size=1, max_size=8))
            out[at : at + len(chunk)] = chunk
        elif kind == "insert":
            out[at:at] = draw(st.binary(min_size=1, max_size=16))
        elif kind == "delete":
            del out[at : at + draw(st.integers(1, 64))]
        else:
            piece = out[at : at + draw(st.integers(1, 64))]
            out[at:at] = piece
    return bytes(out)


_FIELD = re.compile(rb"[^\s,]+")


@st.composite
def retyped_fields(draw, data: bytes, hot: int | None = None):
    """`data` with 1 to 3 of its whitespace- or comma-separated fields replaced by a value of another type."""
    out = data
    for _ in range(draw(st.integers(1, 3))):
        fields = [m.span() for m in _FIELD.finditer(out)]
        if hot and draw(st.booleans()):
            fields = [span for span in fields if span[0] < hot] or fields
        if not fields:
            break
        start, stop = draw(st.sampled_from(fields))
        token = draw(st.sampled_from(ODD_TOKENS) | st.text(max_size=6))
        out = out[:start] + token.encode("utf-8", "surrogatepass") + out[stop:]
    return out


def json_values():
    """Any JSON-like value: null, booleans, integers (huge too), floats (non-finite too), text, lists, mappings."""
    scalars = (st.none() | st.booleans() | st.integers() | st.integers(-2**70, 2**70)
               | st.floats(allow_nan=True, allow_infinity=True) | st.text(max_size=12))
    return st.recursive(scalars, lambda inner: st.lists(inner, max_size=3)
                        | st.dictionaries(st.text(max_size=6), inner, max_size=3), max_leaves=6)


def _paths(value, prefix=()):
    yield prefix
    if isinstance(value, dict):
        for key, item in value.items():
            yield from _paths(item, (*prefix, key))
    elif isinstance(value, list):
        for index, item in enumerate(value):
            yield from _paths(item, (*prefix, index))


@st.composite
def retyped_value(draw, data):
    """A deep copy of `data` (parsed YAML or JSON) with one value replaced, one key deleted or one key added."""
    import copy

    out = copy.deepcopy(data)
    paths = [p for p in _paths(out) if p]
    path = draw(st.sampled_from(paths))
    parent = out
    for part in path[:-1]:
        parent = parent[part]
    action = draw(st.sampled_from(("replace", "replace", "delete", "add")))
    if action == "delete" and isinstance(parent, dict):
        del parent[path[-1]]
    elif action == "add" and isinstance(parent, dict):
        parent[draw(st.text(min_size=1, max_size=8))] = draw(json_values())
    else:
        parent[path[-1]] = draw(json_values())
    return out


def run_in_process(cli, argv) -> tuple[int, str, str]:
    """Run a command line's ``cli(argv)`` in this process: (exit status, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            status = cli(argv)
        except SystemExit as exc:  # argparse
            status = exc.code
    return status, out.getvalue(), err.getvalue()


def assert_refused(status: int, stdout: str, stderr: str, outputs=(), folder: Path | None = None) -> None:
    """Exit 2, one line on stderr and nothing on stdout, none of `outputs` written and no part-written file left."""
    assert status == 2, f"exit {status}: {stderr[-2000:]}"
    lines = stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), f"not one error line: {stderr[-2000:]!r}"
    assert stdout == "", stdout[-500:]
    for path in outputs:
        assert not Path(path).exists(), f"{path} written although the command failed"
    if folder is not None:
        left = sorted(p.name for p in Path(folder).glob(".*.part"))
        assert not left, f"part-written files left: {left}"
