r"""A campaign's cases: the table of drum cases a workflow config asks for.

:func:`expand_campaign` turns the ``campaign`` block of a workflow config
(scenes, fixed scene fields and sweeps over any scene field) into a list of
named, validated :class:`Case` objects; :func:`case_scene` rebuilds one
case's scene from its scene file and dotted overrides.
"""

import copy
import itertools
import json
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from dem_cases.errors import SceneError
from dem_cases.spec import SCENES_DIR, Scene, load_scene, parse_scene
from drumflow.campaign.errors import CampaignError

__all__ = ["Case", "apply_overrides", "case_scene", "expand_campaign", "scene_file"]


@dataclass(frozen=True)
class Case:
    """One drum case of a campaign.

    Attributes
    ----------
    name : str
        The case's name: the wildcard ``{case}`` of the workflow.
    scene_path : Path
        The scene file the case starts from.
    overrides : dict
        Scene fields set for this case, as dotted names (``"drum.omega"``).
    scene : Scene
        The validated scene with the overrides applied.
    series : str
        The case's rotation-rate series: cases whose scenes differ in Omega
        alone (or in the seed) share it, and Eq. 14 is fitted per series,
        since Phi_M and p belong to one drum and one material. Named after
        its first case, without the Omega part.
    """

    name: str
    scene_path: Path
    overrides: dict
    scene: Scene
    series: str

    @property
    def omega(self) -> float:
        """The drum's rotation rate, in sqrt(g/d)."""
        return self.scene.drum.omega

    @property
    def radius(self) -> float:
        """The drum radius H, in grain diameters."""
        return self.scene.drum.radius


def scene_file(scene: str, base_dir: str | Path = ".") -> Path:
    """The path of a scene: a built-in name (``default``, ``smoke``) or a YAML path relative to `base_dir`.

    Raises
    ------
    CampaignError
        If neither a built-in scene nor a file of that name exists.
    """
    builtin = SCENES_DIR / f"{scene}.yaml"
    if "/" not in scene and not scene.endswith((".yaml", ".yml")) and builtin.is_file():
        return builtin
    path = Path(base_dir) / scene
    if not path.is_file():
        known = ", ".join(sorted(p.stem for p in SCENES_DIR.glob("*.yaml")))
        msg = f"scene {scene!r}: no such file ({path}) and no built-in scene of that name (known: {known})"
        raise CampaignError(msg)
    return path


def apply_overrides(data: Mapping, overrides: Mapping[str, Any], source: str = "set") -> dict:
    """A copy of the scene data `data` with the dotted fields of `overrides` set.

    Parameters
    ----------
    data : mapping
        A scene as plain data (groups of fields).
    overrides : mapping of str to value
        ``{"drum.omega": 0.02, "phases.average": {"seconds": 2.0}}``.
    source : str
        What to call the overrides in error messages.

    Raises
    ------
    CampaignError
        If a dotted name passes through a field that is not a group.

    Examples
    --------
    >>> apply_overrides({"drum": {"omega": 0.01}}, {"drum.omega": 0.02})
    {'drum': {'omega': 0.02}}
    """
    out = copy.deepcopy(dict(data))
    for dotted, value in overrides.items():
        parts = dotted.split(".")
        node = out
        for depth, part in enumerate(parts[:-1]):
            child = node.setdefault(part, {})
            if not isinstance(child, dict):
                where = ".".join(parts[: depth + 1])
                msg = f"{source}: {dotted!r} passes through {where!r}, which is a value, not a group of fields"
                raise CampaignError(msg)
            node = child
        node[parts[-1]] = copy.deepcopy(value)
    return out


def _format_value(value: Any) -> str:
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, Mapping):
        return "-".join(f"{k}{_format_value(v)}" for k, v in value.items())
    return str(value)


def _case_name(prefix: str, point: Mapping[str, Any]) -> str:
    parts = [prefix] + [f"{key.split('.')[-1]}{_format_value(value)}" for key, value in point.items()]
    return "_".join(parts).replace("/", "-").replace(" ", "")


def _series_key(scene: Scene) -> str:
    """What a case's scene is apart from its rotation rate and seed, as canonical JSON."""
    data = scene.to_dict()
    data.pop("seed", None)
    data.get("drum", {}).pop("omega", None)
    return json.dumps(data, sort_keys=True, default=str)


def expand_campaign(campaign: Mapping, base_dir: str | Path = ".") -> list[Case]:
    """The cases of a campaign config: each group's scene, its fixed fields, and every point of its sweep.

    Parameters
    ----------
    campaign : mapping
        The ``campaign`` block of ``config/config.yaml``: ``name``, optional
        ``set`` (dotted scene fields fixed for every group) and ``groups``,
        each group with ``scene``, optional ``label``, ``set`` (dotted scene
        fields fixed for the group, over the campaign's) and ``sweep`` (dotted
        scene fields mapped to lists of values; every combination is a case).
    base_dir : path-like
        Folder that relative scene paths start from.

    Returns
    -------
    list of Case
        In config order, the sweep's last field varying fastest. A case is
        named ``<campaign>_<label>_<field><value>...`` from the last part of
        each swept field, e.g. ``demo_default_omega0.02``.

    Raises
    ------
    CampaignError
        On an unknown scene, two cases with the same name, or a dotted name
        through a value.
    SceneError
        If a case's scene does not validate; the message names the case and
        the field.
    """
    prefix = campaign["name"]
    cases = []
    series: dict[str, str] = {}
    for index, group in enumerate(campaign["groups"]):
        path = scene_file(group["scene"], base_dir)
        base = load_scene(path).to_dict()
        label = group.get("label", path.stem)
        fixed = {**campaign.get("set", {}), **group.get("set", {})}
        sweep = dict(group.get("sweep", {}))
        keys = list(sweep)
        for values in itertools.product(*(sweep[k] for k in keys)) if keys else [()]:
            point = dict(zip(keys, values, strict=True))
            name = _case_name(f"{prefix}_{label}", point)
            overrides = {**fixed, **point}
            source = f"campaign.groups[{index}] (case {name})"
            data = apply_overrides(base, overrides, source=source)
            try:
                scene = parse_scene(data, source=source)
            except SceneError as exc:
                raise SceneError(f"{exc} [scene {path}]") from None
            without_omega = {k: v for k, v in point.items() if k != "drum.omega"}
            label_of_series = series.setdefault(_series_key(scene), _case_name(f"{prefix}_{label}", without_omega))
            cases.append(Case(name=name, scene_path=path, overrides=overrides, scene=scene, series=label_of_series))
    names = [c.name for c in cases]
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        msg = f"campaign {prefix!r}: two cases would be named {repeated[0]!r}; give the groups distinct 'label's"
        raise CampaignError(msg)
    return cases


def case_scene(scene_path: str | Path, overrides: Mapping[str, Any], name: str = "<case>") -> Scene:
    """The scene of one case: the scene file with the case's dotted fields set, validated.

    Raises
    ------
    SceneError
        Naming the case and the offending field.
    """
    data = apply_overrides(load_scene(scene_path).to_dict(), overrides, source=name)
    return parse_scene(data, source=f"case {name}")

