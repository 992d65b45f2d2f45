"""Synthetic drum runs with known profiles, shared by the postproc tests."""

from pathlib import Path

import pytest

from postproc.synthetic import SyntheticDrum

DATA = Path(__file__).resolve().parents[1] / "data" / "postproc"
N_FRAMES = 60
SEED = 20240611


@pytest.fixture(scope="session")
def smoke_dir() -> Path:
    """Two frames of a real LIGGGHTS run, text and binary (see its README)."""
    return DATA / "liggghts_smoke"


@pytest.fixture(scope="session")
def drum() -> SyntheticDrum:
    """The default synthetic drum: H = 16 d, W = 3 d, theta = 40 deg, counter-clockwise."""
    return SyntheticDrum()


@pytest.fixture(scope="session")
def synthetic_run(tmp_path_factory, drum):
    """The same 60 frames (3-frame transient) as text and as binary dumps, with a scene.json.

    Returns a dict with the run directories ``text`` and ``binary``.
    """
    out = {}
    for kind in ("text", "binary"):
        root = tmp_path_factory.mktemp(f"synthetic_{kind}")
        drum.write_dumps(root, N_FRAMES, seed=SEED, kind=kind, transient_frames=3.0)
        out[kind] = root
    return out


@pytest.fixture(scope="session")
def synthetic_profile(synthetic_run):
    """The default profiles of the binary synthetic run."""
    from postproc.geometry import DrumGeometry
    from postproc.profiles import coarse_grain_dumps

    root = synthetic_run["binary"]
    return coarse_grain_dumps([root / "dumps"], DrumGeometry.from_scene(root / "scene.json"))
