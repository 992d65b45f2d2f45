"""Scene fixtures: the bundled smoke scene as data, and a way to write variants."""

from pathlib import Path

import pytest
import yaml

from tests.dem_cases.scenes import smoke_scene_data


@pytest.fixture
def smoke_data() -> dict:
    """The smoke scene as plain data, fresh for each test."""
    return smoke_scene_data()


@pytest.fixture
def write_scene(tmp_path):
    """Write plain data (or raw text) as a scene file and return its path."""

    def write(data, name: str = "scene.yaml") -> Path:
        path = tmp_path / name
        path.write_text(data if isinstance(data, str) else yaml.safe_dump(data))
        return path

    return write
