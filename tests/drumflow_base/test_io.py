"""drumflow_base.io: atomic output, a file appears whole or not at all, or is one clear error."""

import errno
import math
import os
import stat
from pathlib import Path

import pytest

from drumflow_base.errors import DrumflowError
from drumflow_base.io import OutputError, Tee, atomic_open, check_output_path, write_json


def test_a_failed_write_leaves_nothing(tmp_path):
    target = tmp_path / "out" / "result.csv"
    with pytest.raises(RuntimeError), atomic_open(target) as handle:
        handle.write("half a table")
        raise RuntimeError("killed")
    assert not target.exists()
    assert list(tmp_path.iterdir()) == []  # not even the folder made for it


def test_an_old_file_survives_a_failed_rewrite(tmp_path):
    target = tmp_path / "result.json"
    write_json(target, {"a": 1})
    with pytest.raises(ValueError, match="Out of range float"):
        write_json(target, {"a": math.nan})  # NaN is never written as a result
    assert target.read_text() == '{\n  "a": 1\n}\n'


def test_files_get_the_mode_open_would_give(tmp_path):
    umask = os.umask(0o022)
    try:
        write_json(tmp_path / "r.json", [])
    finally:
        os.umask(umask)
    assert stat.S_IMODE((tmp_path / "r.json").stat().st_mode) == 0o644


def _unwritable(tmp_path: Path) -> list[Path]:
    # The tests run as root, whom chmod does not stop: a path under a regular file, or in /proc, does.
    (tmp_path / "a-file").write_text("x")
    return [tmp_path / "a-file" / "result.json", tmp_path / "a-file" / "deeper" / "result.json",
            Path("/proc/drumflow-no-such/result.json"), tmp_path]


@pytest.mark.parametrize("which", range(4))
def test_an_unwritable_path_is_one_clear_error_and_nothing_written(tmp_path, which):
    target = _unwritable(tmp_path)[which]
    before = sorted(tmp_path.rglob("*"))
    with pytest.raises(OutputError) as error:
        write_json(target, {"a": 1})
    message = str(error.value)
    assert message.startswith(f"{target}: cannot write (") and "\n" not in message
    assert isinstance(error.value, DrumflowError) and isinstance(error.value, OSError)
    assert sorted(tmp_path.rglob("*")) == before
    if which != 2:  # /proc looks writable until a file is made in it
        with pytest.raises(OutputError, match=rf"^{target}: cannot write"):
            check_output_path(target)


def test_a_writable_path_passes_the_early_check(tmp_path):
    check_output_path(tmp_path / "new" / "folder" / "result.json")
    assert list(tmp_path.iterdir()) == []


def test_a_full_disk_is_one_clear_error_and_leaves_no_partial_file(small_tmpfs):
    disk = small_tmpfs(64 * 1024)
    (disk / "old.json").write_text('{"kept": true}\n')
    for target, size in ((disk / "result.bin", 200_000), (disk / "new" / "result.bin", 200_000),
                         (disk / "old.json", 200_000), (disk / "small.bin", 62_000)):
        with pytest.raises(OutputError, match=rf"^{target}: cannot write \(No space left on device\)$") as error:
            with atomic_open(target, "wb") as handle:
                for _ in range(size // 1000):
                    handle.write(b"x" * 1000)
        assert error.value.errno == errno.ENOSPC
        assert sorted(p.name for p in disk.rglob("*")) == ["old.json"], "a partial file or folder was left"
    assert (disk / "old.json").read_text() == '{"kept": true}\n'


def test_an_error_inside_the_block_that_is_not_the_outputs_keeps_its_type(tmp_path):
    with pytest.raises(FileNotFoundError), atomic_open(tmp_path / "out.txt") as handle:
        handle.write((tmp_path / "no-such-input").read_text())
    assert list(tmp_path.iterdir()) == []


def test_a_read_only_file_system_is_refused_early_and_on_write(small_tmpfs):
    import subprocess

    disk = small_tmpfs(64 * 1024)
    subprocess.run(["mount", "-o", "remount,ro", str(disk)], check=True)
    target = disk / "sub" / "result.json"
    with pytest.raises(OutputError, match=r"cannot write \(.* is on a read-only file system\)"):
        check_output_path(target)
    with pytest.raises(OutputError, match=r"cannot write \(Read-only file system\)"):
        write_json(target, [])


class _Counting:
    """A stream that records what it was given and how often it was flushed."""

    def __init__(self):
        self.text, self.flushes = "", 0

    def write(self, text):
        self.text += text

    def flush(self):
        self.flushes += 1


def test_a_tee_writes_everything_to_every_stream_and_flushes_each_write():
    terminal, log = _Counting(), _Counting()
    tee = Tee(terminal, log)
    tee.write("case: 10% done\n")
    tee.write("case: 20% done\n")
    tee.flush()
    for stream in (terminal, log):
        assert stream.text == "case: 10% done\ncase: 20% done\n"
        assert stream.flushes == 2  # one per write: a killed job's log still holds its last line


def test_docstring_examples():
    import doctest

    import drumflow_base.io

    result = doctest.testmod(drumflow_base.io)
    assert result.failed == 0 and result.attempted > 0
