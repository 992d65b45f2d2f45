"""A real LIGGGHTS run of the smoke drum, read by every path and turned into profiles (about 15 s)."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from postproc.dumps import expand_dump_paths, read_dumps
from postproc.geometry import DrumGeometry
from postproc.profiles import ProfileSettings, coarse_grain

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.dem
def test_smoke_drum_dumps_read_alike_and_give_profiles(tmp_path):
    run = tmp_path / "smoke"
    subprocess.run([sys.executable, "-m", "dem_cases", "render", str(ROOT / "dem_cases/scenes/smoke.yaml"), "-o", str(run)],
                   check=True, capture_output=True, cwd=ROOT)
    derived = json.loads((run / "scene.json").read_text())["derived"]
    rotate = run / "rotate.lmp"
    lines = rotate.read_text().splitlines()
    at = next(i for i, line in enumerate(lines) if line.startswith("run "))
    lines[at:at] = [f"dump frames_bin all custom {derived['dump_every_steps']} dumps/drum.*.bin {' '.join(derived['dump_columns'])}",
                    "dump_modify frames_bin sort id pad 10"]
    rotate.write_text("\n".join(lines) + "\n")
    subprocess.run([sys.executable, "-m", "dem_cases", "run", str(run)], check=True, capture_output=True, cwd=ROOT, timeout=300)

    geometry = DrumGeometry.from_scene(run)
    binary = list(read_dumps(expand_dump_paths([run / "dumps"], prefer="binary"), reader="binary", columns=geometry.dump_columns))
    for reader in ("mdanalysis", "pandas"):
        text = list(read_dumps(expand_dump_paths([run / "dumps"], prefer="text"), reader=reader))
        assert [f.step for f in text] == [f.step for f in binary]
        for a, b in zip(text, binary):
            assert_allclose(a.positions_si, b.positions_si, rtol=5.1e-6, atol=1e-8)
            assert_allclose(a.velocities_si, b.velocities_si, rtol=5.1e-6, atol=1e-9)
    assert binary[0].n_atoms == derived["particle_count"]

    profile = coarse_grain(binary, geometry, ProfileSettings(start_frame=len(binary) // 2))
    md = profile.metadata
    assert 30.0 < md["theta_deg"] < 50.0
    assert md["rotation_sense"] == "counter-clockwise"  # the scene turns the drum counter-clockwise
    assert 0.85 * md["omega"] < md["bed_omega"] < 1.01 * md["omega"]
    flowing = profile.velocity_rel[(profile.z > -1.5) & (profile.z < 0)]
    assert np.all(flowing > 0.3)  # downhill at the surface
    assert md["noise_floor"] < 0.05 * np.max(profile.velocity_rel)
