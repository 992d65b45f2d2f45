"""Reading LIGGGHTS' output: thermo rows, loops with their timing breakdown, errors."""

import pytest

from dem_cases.logs import TIMING_PARTS, LogParser, parse_log

# The tail of one rotating run as LIGGGHTS 3.8 prints it (the paper drum, 3000 steps).
LOG = """\
Setting up run at Mon Dec 21 17:41:47 2026
    Step    Atoms         KinEng          bed_x          bed_y       wall_sli
   69120    21931    0.070623300    0.071342787   -0.062803015     0.97933754
   72120    21931    0.071000000    0.071400000   -0.062800000     0.97900000
Loop time of 73.9 on 1 procs for 3000 steps with 21931 atoms, finish time Mon Dec 21 18:01:00 2026


Pair  time (%) = 22.9 (31.0)
Neigh time (%) = 15.1 (20.4)
Comm  time (%) = 0.2 (0.3)
Outpt time (%) = 0.07 (0.1)
Other time (%) = 35.6 (48.2)

Nlocal:    21931 ave 21931 max 21931 min
Total # of neighbors = 90000
Neighbor list builds = 600
Dangerous builds = 0
WARNING: something harmless
"""


def test_loop_carries_its_timing_breakdown_and_rebuilds(tmp_path):
    path = tmp_path / "log.liggghts"
    path.write_text(LOG)
    parser = parse_log(path)
    (loop,) = parser.loops
    assert (loop.seconds, loop.procs, loop.steps, loop.atoms) == (73.9, 1, 3000, 21931)
    assert loop.timing == {"Pair": 22.9, "Neigh": 15.1, "Comm": 0.2, "Outpt": 0.07, "Other": 35.6}
    assert set(loop.timing) <= set(TIMING_PARTS)
    assert loop.neighbor_builds == 600
    assert [row.step for row in parser.rows] == [69120, 72120]
    assert parser.warnings == ["WARNING: something harmless"]


def test_each_breakdown_goes_to_its_own_loop():
    parser = LogParser()
    second = LOG.replace("3000 steps", "10 steps").replace("= 600", "= 2").replace("22.9 (31.0)", "1.5 (50.0)")
    for line in (LOG + second).splitlines():
        parser.feed(line)
    first, last = parser.loops
    assert first.timing["Pair"] == 22.9 and first.neighbor_builds == 600
    assert last.timing["Pair"] == 1.5 and last.neighbor_builds == 2 and last.steps == 10


def test_a_breakdown_line_before_any_loop_is_ignored():
    parser = LogParser()
    parser.feed("Pair  time (%) = 1.0 (10.0)")
    parser.feed("Neighbor list builds = 3")
    assert parser.loops == []


@pytest.mark.parametrize("line", ["Loop time of x on 1 procs for 3 steps with 4 atoms"])
def test_a_malformed_loop_line_is_no_loop(line):
    parser = LogParser()
    parser.feed(line)
    assert parser.loops == []
