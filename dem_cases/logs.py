"""Reading what LIGGGHTS prints: thermo rows, loop timings and errors.

The same parser serves the live output of a run (line by line, for progress
and failure detection) and the log files afterwards (for the diagnostics).
"""

import re
from dataclasses import dataclass, field
from pathlib import Path

_LOOP = re.compile(
    r"^Loop time of (?P<seconds>[-+0-9.eE]+) on (?P<procs>\d+) procs for (?P<steps>\d+) steps"
    r" with (?P<atoms>\d+) atoms"
)
_SHARE = re.compile(r"^(?P<part>Pair|Neigh|Comm|Outpt|Modify|Other)\s+time \(%\) = (?P<seconds>[-+0-9.eE]+) \(")
_BUILDS = re.compile(r"^Neighbor list builds = (?P<builds>\d+)")

TIMING_PARTS = ("Pair", "Neigh", "Comm", "Outpt", "Modify", "Other")
"""The parts of LIGGGHTS' timing breakdown after each ``run``, in the order it prints them."""


@dataclass
class ThermoRow:
    """One thermo line: the columns of ``dem_cases.deck.THERMO_COLUMNS``."""

    step: int
    atoms: int
    ke: float
    bed_x: float
    bed_y: float
    wall_slip: float


@dataclass
class Loop:
    """One ``Loop time`` line: a finished ``run`` command."""

    seconds: float
    procs: int
    steps: int
    atoms: int
    timing: dict[str, float] = field(default_factory=dict)
    """Seconds spent in each part of :data:`TIMING_PARTS` that LIGGGHTS printed for this run."""
    neighbor_builds: int | None = None
    """How many times this run rebuilt its neighbour lists."""


@dataclass
class LogParser:
    """Feed lines with :meth:`feed`; rows, loops, errors and warnings accumulate.

    A thermo block starts at a header line beginning with ``Step`` and ends
    at its ``Loop time`` line; other lines inside it (insertion reports,
    warnings) are skipped.
    """

    rows: list[ThermoRow] = field(default_factory=list)
    loops: list[Loop] = field(default_factory=list)
    errors: list[str] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    _in_thermo: bool = False

    def feed(self, line: str) -> ThermoRow | None:
        """Parse one line; return the thermo row it holds, if any."""
        text = line.strip()
        if not text:
            return None
        if text.startswith("ERROR"):
            self.errors.append(text)
            return None
        if text.startswith("WARNING"):
            self.warnings.append(text)
            return None
        if text.startswith("Step"):
            self._in_thermo = True
            return None
        if self.loops and (share := _SHARE.match(text)):
            self.loops[-1].timing[share["part"]] = float(share["seconds"])
            return None
        if self.loops and (builds := _BUILDS.match(text)):
            self.loops[-1].neighbor_builds = int(builds["builds"])
            return None
        match = _LOOP.match(text)
        if match:
            self._in_thermo = False
            self.loops.append(
                Loop(float(match["seconds"]), int(match["procs"]), int(match["steps"]), int(match["atoms"]))
            )
            return None
        if not self._in_thermo:
            return None
        parts = text.split()
        if len(parts) != 6:
            return None
        try:
            row = ThermoRow(int(parts[0]), int(parts[1]), *(float(p) for p in parts[2:]))
        except ValueError:
            return None
        self.rows.append(row)
        return row


def parse_log(path: str | Path) -> LogParser:
    """Parse a whole LIGGGHTS log file."""
    parser = LogParser()
    with open(path, errors="replace") as handle:
        for line in handle:
            parser.feed(line)
    return parser
