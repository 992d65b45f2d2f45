"""Scene data for the dem_cases tests: the bundled smoke scene, and variants of it by dotted field."""

import copy

import yaml

from dem_cases.spec import builtin_scene, parse_scene


def smoke_scene_data() -> dict:
    """The smoke scene as plain data (its 5.0e6 read as a number, which YAML 1.1 reads as a string)."""
    return yaml.safe_load(builtin_scene("smoke").read_text().replace("5.0e6", "5.0e+6"))


def scene_with(data: dict, **changes):
    """The validated scene of `data` with dotted fields changed (``**{"drum.omega": 0.04}``); `data` is left alone."""
    data = copy.deepcopy(data)
    for dotted, value in changes.items():
        *parents, last = dotted.split(".")
        node = data
        for part in parents:
            node = node.setdefault(part, {})
        node[last] = value
    return parse_scene(data)
