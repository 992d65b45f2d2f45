"""Contact lists from ``dump local``: hand-written files, every bad input, and a real LIGGGHTS run."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from postproc.contacts import (
    PAIR_COLUMNS,
    WALL_COLUMNS,
    contact_files,
    contact_layout,
    read_contact_dump,
    read_contacts,
)
from postproc.errors import DumpFormatError

ROOT = Path(__file__).resolve().parents[2]


def local_frame(step, rows, boundary="ff ff ff", box=((-0.03, 0.03), (-0.03, 0.03), (0.0, 0.007)), count=None):
    """One frame of a LIGGGHTS dump local file, as text."""
    ncol = len(rows[0]) if rows else len(PAIR_COLUMNS)
    lines = ["ITEM: TIMESTEP", str(step), "ITEM: NUMBER OF ENTRIES", str(len(rows) if count is None else count),
             f"ITEM: BOX BOUNDS {boundary}", *(f"{lo} {hi}" for lo, hi in box),
             "ITEM: ENTRIES " + " ".join(f"c_pair_contacts[{k}]" for k in range(1, ncol + 1)) + " "]
    lines += [" ".join(f"{v:g}" for v in row) + " " for row in rows]
    return "\n".join(lines) + "\n"


def pair_row(p1, p2, ids=(1, 2), periodic=0, force=(0.0, 1e-3, 0.0)):
    p1, p2 = np.asarray(p1, float), np.asarray(p2, float)
    return [*p1, *p2, *ids, periodic, *force, *(0.5 * (p1 + p2))]


def test_pair_frames_read_back_in_step_order(tmp_path):
    rows = [pair_row((0.0, 0.0, 0.001), (0.0, -0.003, 0.001), force=(1e-4, 2e-3, 0.0)),
            pair_row((0.003, 0.0, 0.001), (0.0, 0.0, 0.001), ids=(3, 1), force=(1.5e-3, 0.0, -1e-5))]
    (tmp_path / "pair_contacts.0000002000.local").write_text(local_frame(2000, rows[:1]))
    (tmp_path / "pair_contacts.0000001000.local").write_text(local_frame(1000, rows))
    (tmp_path / "wall_contacts.0000001000.local").write_text(local_frame(1000, []))  # another kind: left alone
    frames = read_contacts([tmp_path], "pair")
    assert [f.step for f in frames] == [1000, 2000]
    assert [f.n_contacts for f in frames] == [2, 1]
    first = frames[0]
    assert_allclose(first.force_si, [[1e-4, 2e-3, 0.0], [1.5e-3, 0.0, -1e-5]])
    assert_allclose(first.branch_si(), [[0.0, 0.003, 0.0], [0.003, 0.0, 0.0]], atol=1e-15)
    assert_allclose(first.contact_point_si[0], [0.0, -0.0015, 0.001])
    assert first.values["id1"].tolist() == [1.0, 3.0]


def test_an_empty_frame_has_no_contacts(tmp_path):
    path = tmp_path / "pair_contacts.1.local"
    path.write_text(local_frame(1, []))
    (frame,) = read_contact_dump(path, "pair")
    assert frame.n_contacts == 0 and frame.branch_si().shape == (0, 3)


def test_several_frames_in_one_file(tmp_path):
    path = tmp_path / "all.local"
    row = pair_row((0.0, 0.0, 0.001), (0.0, -0.003, 0.001))
    path.write_text(local_frame(10, [row]) + local_frame(20, [row, row]))
    assert [(f.step, f.n_contacts) for f in read_contact_dump(path, "pair")] == [(10, 1), (20, 2)]


def test_periodic_branch_takes_the_nearest_image(tmp_path):
    # Grains 1 and 2 touch across the periodic z boundary of a box 0.007 m long.
    row = pair_row((0.0, 0.0, 0.0065), (0.0, 0.0, 0.0005), periodic=1)
    path = tmp_path / "pair_contacts.5.local"
    path.write_text(local_frame(5, [row], boundary="ff ff pp"))
    (frame,) = read_contact_dump(path, "pair")
    assert_allclose(frame.branch_si(), [[0.0, 0.0, -0.001]], atol=1e-15)


def test_wall_frames_keep_the_wall_contact_point(tmp_path):
    row = [-0.01, -0.02, 0.0, -0.01, -0.02, 0.0015, 0, 1, 17, 1e-4, -2e-4, 3e-3]
    path = tmp_path / "wall_contacts.0000000100.local"
    path.write_text(local_frame(100, [row]))
    (frame,) = read_contacts([tmp_path], "wall")
    assert frame.kind == "wall" and frame.values["id"].tolist() == [17.0]
    assert_allclose(frame.contact_point_si, [[-0.01, -0.02, 0.0]])
    assert_allclose(frame.position_si, [[-0.01, -0.02, 0.0015]])
    assert_allclose(frame.force_si, [[1e-4, -2e-4, 3e-3]])
    assert len(WALL_COLUMNS) == len(row)


def test_the_layout_comes_from_scene_json(tmp_path):
    with pytest.raises(DumpFormatError, match="missing.json: not found"):
        contact_layout(tmp_path / "missing.json")
    (tmp_path / "scene.json").write_text(json.dumps({"derived": {"contact_dumps": {"pair": {"columns": ["a"]}}}}))
    assert contact_layout(tmp_path) == {"pair": {"columns": ["a"]}}
    (tmp_path / "scene.json").write_text(json.dumps({"derived": {}}))
    assert contact_layout(tmp_path) is None


def _bad_files():
    good = pair_row((0.0, 0.0, 0.001), (0.0, -0.003, 0.001))
    frame = local_frame(7, [good, good])
    lines = frame.splitlines()
    return [
        ("", "empty contact dump"),
        (frame.replace("ITEM: NUMBER OF ENTRIES\n2", "ITEM: NUMBER OF ATOMS\n2"), "unknown header item"),
        ("\n".join(lines[:-1]) + "\n", "truncated, 1 of 2 entry lines"),
        (frame.replace(" 1 2 0 ", " 1 2 "), "entry line 0 holds 14 values, 15 expected"),
        (frame.replace(" 1 2 0 ", " 1 nan 0 ", 1), "not finite"),
        (frame.replace(" 1 2 0 ", " 1 x 0 ", 1), "not a number"),
        (frame.replace("c_pair_contacts[15] ", ""), "14 columns in the file, but 15 names"),
        ("\n".join(lines[:4]) + "\n", "truncated header"),
        ("hello\n", "malformed header line"),
        (frame.replace("ITEM: TIMESTEP\n7", "ITEM: TIMESTEP\nseven"), "unreadable header value"),
    ]


@pytest.mark.parametrize(("text", "words"), _bad_files())
def test_bad_files_name_the_file_and_frame(tmp_path, text, words):
    path = tmp_path / "pair_contacts.0000000007.local"
    path.write_text(text)
    with pytest.raises(DumpFormatError, match=str(path).replace(".", r"\.")) as info:
        read_contact_dump(path, "pair")
    assert words in str(info.value)
    assert "\n" not in str(info.value)


def test_two_frames_at_one_step_are_refused(tmp_path):
    row = pair_row((0.0, 0.0, 0.001), (0.0, -0.003, 0.001))
    (tmp_path / "pair_contacts.1.local").write_text(local_frame(3, [row]))
    (tmp_path / "pair_contacts.2.local").write_text(local_frame(3, [row]))
    with pytest.raises(DumpFormatError, match="a second pair contact frame at step 3"):
        read_contacts([tmp_path], "pair")


def test_missing_contact_dumps_say_how_to_get_them(tmp_path):
    with pytest.raises(DumpFormatError, match="no pair contact dumps .*output.contacts: true"):
        contact_files([tmp_path], "pair")
    with pytest.raises(DumpFormatError, match="no such contact dump"):
        contact_files([tmp_path / "nothere"], "pair")
    with pytest.raises(DumpFormatError, match="lack fx"):
        read_contact_dump(tmp_path / "x.local", "pair", columns=("x1", "y1", "z1", "x2", "y2", "z2"))
    with pytest.raises(ValueError, match="kind='grains'"):
        contact_files([tmp_path], "grains")


def test_coulomb_limit_caps_only_the_tangential_excess(tmp_path):
    # Branch along y; force 1 mN normal, 0.5 mN tangential: capped to 0.4 mN at mu = 0.4, kept at mu = 0.6.
    row = pair_row((0.0, 0.003, 0.001), (0.0, 0.0, 0.001), force=(5e-4, 1e-3, 0.0))
    path = tmp_path / "pair_contacts.1.local"
    path.write_text(local_frame(1, [row]))
    (frame,) = read_contact_dump(path, "pair")
    assert_allclose(frame.coulomb_limited_force_si(0.4), [[4e-4, 1e-3, 0.0]], atol=1e-15)
    assert_allclose(frame.coulomb_limited_force_si(0.6), frame.force_si)
    wall = [0.01, 0.02, 0.0, 0.01, 0.02, 0.0015, 0, 0, 9, 3e-3, 0.0, 2e-3]  # the wall at z = 0 pushes +z
    path = tmp_path / "wall_contacts.1.local"
    path.write_text(local_frame(1, [wall]))
    (frame,) = read_contact_dump(path, "wall")
    assert_allclose(frame.normal(), [[0.0, 0.0, 1.0]])
    assert_allclose(frame.coulomb_limited_force_si(0.3), [[6e-4, 0.0, 2e-3]], atol=1e-15)
    with pytest.raises(ValueError, match="friction=-1"):
        frame.coulomb_limited_force_si(-1)


@pytest.mark.dem
def test_liggghts_contact_lists_give_the_forces_on_the_grains(tmp_path):
    """A short smoke run with output.contacts, LIGGGHTS' own forces and stress/atom beside (about 10 s).

    Per grain away from the drum wall, the listed grain-grain and end-wall
    forces, limited to their Coulomb cones, plus gravity must give the
    total force LIGGGHTS integrates (``fx fy fz``; the end walls' part from
    ``store_force``); unlimited they do not. Summed over the drum, the
    listed l_a f_b must give LIGGGHTS' stress/atom, -(m v v + sum l f / 2)
    per atom, component by component: so the columns, the grain the force
    acts on and the branch vector are read right.
    """
    import yaml

    data = yaml.safe_load((ROOT / "dem_cases/scenes/smoke.yaml").read_text().replace("5.0e6", "5.0e+6"))
    data["phases"]["transient"] = {"seconds": 0.1}
    data["phases"]["average"] = {"seconds": 0.3}
    data["output"] = {"contacts": True}
    scene = tmp_path / "scene.yaml"
    scene.write_text(yaml.safe_dump(data))
    run = tmp_path / "run"
    subprocess.run([sys.executable, "-m", "dem_cases", "render", str(scene), "-o", str(run)], check=True,
                   capture_output=True, cwd=ROOT)
    derived = json.loads((run / "scene.json").read_text())["derived"]
    every = derived["dump_every_steps"]
    rotate = run / "rotate.lmp"
    lines = [line + " store_force yes" if line.startswith("fix end_walls") else line
             for line in rotate.read_text().splitlines()]
    at = next(i for i, line in enumerate(lines) if line.startswith("restart "))  # before the contact dumps
    lines[at + 1:at + 1] = [
        "compute atom_stress all stress/atom",
        f"dump check all custom {every} dumps/check.*.forces id x y vx vy vz fx fy fz f_force_end_walls[1]"
        " f_force_end_walls[2] f_force_end_walls[3] " + " ".join(f"c_atom_stress[{k}]" for k in range(1, 7)),
        "dump_modify check sort id pad 10",
    ]
    rotate.write_text("\n".join(lines) + "\n")
    subprocess.run([sys.executable, "-m", "dem_cases", "run", str(run)], check=True, capture_output=True, cwd=ROOT,
                   timeout=300)

    layout = contact_layout(run)
    pairs = read_contacts([run / "dumps"], "pair", layout["pair"]["columns"])
    walls = read_contacts([run / "dumps"], "wall", layout["wall"]["columns"])
    start, total = layout["start_step"], derived["steps"]["total"]
    assert [f.step for f in pairs] == list(range(start, total + 1, every)) == [f.step for f in walls]
    mass, d = derived["particle_mass_si"], derived["grain_diameter_si"]
    weight = 9.81 * mass
    friction = data["friction"]
    errors = {"limited": [], "listed": []}
    for pair, wall in zip(pairs, walls, strict=True):
        table = np.loadtxt(run / "dumps" / f"check.{pair.step:010d}.forces", skiprows=9)
        ids = table[:, 0].astype(int)
        assert np.array_equal(ids, np.arange(1, ids.size + 1))
        velocity, total_force, stress = table[:, 3:6], table[:, 6:9], table[:, 12:18]
        wall_forces = table[:, 9:12]
        away = np.hypot(table[:, 1], table[:, 2]) < derived["drum_radius_si"] - 0.6 * d  # off the drum wall
        for name, pf, wf in (("limited", pair.coulomb_limited_force_si(friction["particle_particle"]),
                              wall.coulomb_limited_force_si(friction["particle_end_wall"])),
                             ("listed", pair.force_si, wall.force_si)):
            summed = np.zeros((ids.size, 3))
            np.add.at(summed, pair.values["id1"].astype(int) - 1, pf)
            np.add.at(summed, pair.values["id2"].astype(int) - 1, -pf)
            on_walls = np.zeros((ids.size, 3))
            np.add.at(on_walls, wall.values["id"].astype(int) - 1, wf)
            summed += on_walls
            summed[:, 1] -= weight
            errors[name].append(np.abs(summed - total_force)[away].mean() / weight)
            if name == "limited":
                assert np.abs(on_walls - wall_forces).mean() < 0.02 * weight  # store_force: what the walls applied
        kinetic = mass * np.array([velocity[:, a] @ velocity[:, b] for a, b in ((0, 0), (1, 1), (2, 2), (0, 1),
                                                                                  (0, 2), (1, 2))])
        lf = np.einsum("ca,cb->ab", pair.branch_si(), pair.coulomb_limited_force_si(friction["particle_particle"]))
        ours = np.array([lf[0, 0], lf[1, 1], lf[2, 2], lf[0, 1], lf[0, 2], lf[1, 2]])
        assert_allclose(-stress.sum(axis=0) - kinetic, ours, rtol=0.0, atol=2e-3 * np.abs(ours[:3]).max())
        normal = np.einsum("ca,ca->c", pair.force_si, pair.branch_si())
        assert np.mean(normal > 0) > 0.95  # the force is on grain 1: it pushes grain 1 away from grain 2
        assert_allclose(np.linalg.norm(pair.branch_si(), axis=1), d, rtol=0.05)
        on_lo = wall.values["mesh"] == 0
        assert_allclose(wall.contact_point_si[:, 2], np.where(on_lo, 0.0, derived["drum_thickness_si"]), atol=1e-9)
        assert np.mean(np.where(on_lo, 1.0, -1.0) * wall.force_si[:, 2] > 0) > 0.95  # the wall pushes into the gap
    # Measured per grain, in grain weights, as the flow starts: limited 3e-4 to 6e-3, as listed 0.009 to 0.09.
    assert np.mean(errors["limited"]) < 0.01
    assert all(limited < listed / 3.0 for limited, listed in zip(errors["limited"], errors["listed"], strict=True))
