r"""A campaign's cases: the table of drum cases a workflow config asks for.

:func:`load_campaign_config` reads a workflow config file (YAML), checks it
against the config's JSON schema (:data:`CONFIG_SCHEMA`), fills in the
schema's defaults and expands its cases; :func:`check_campaign_config` does
the same for a config already read, as the workflow's ``common.smk`` holds
it. :func:`expand_campaign` turns the ``campaign`` block of a config
(scenes, fixed scene fields and sweeps over any scene field) into a list of
named, validated :class:`Case` objects; :func:`case_scene` rebuilds one
case's scene from its scene file and dotted overrides.

The schema lives in ``config/schemas/config.schema.yaml`` of the source
checkout; ``drumflow/campaign/config.schema.yaml`` is a symbolic link to it,
declared as package data, so that a checkout (editable install) reads the
file the workflow documents and an installed package carries a copy
(setuptools copies the file the link points to).
"""

import copy
import hashlib
import itertools
import json
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from dem_cases.advisor import DEFAULT_QUANTITIES, TABLE, advise
from dem_cases.errors import SceneError
from dem_cases.spec import SCENES_DIR, Scene, load_scene, parse_scene
from drumflow.campaign.errors import CampaignError

__all__ = ["CONFIG_SCHEMA", "Case", "advice_table", "apply_overrides", "case_scene", "check_campaign_config", "expand_campaign",
           "load_campaign_config", "scene_family", "scene_file"]

CONFIG_SCHEMA = Path(__file__).with_name("config.schema.yaml")
"""The JSON schema (in YAML) of a workflow config."""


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
    branch_from : str or None
        The case whose steady flowing bed this case starts from (its group's
        ``branch_from``, :mod:`dem_cases.branches`); None for a case that
        turns its own fill.
    """

    name: str
    scene_path: Path
    overrides: dict
    scene: Scene
    series: str
    branch_from: str | None = None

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
    path = Path(base_dir) / scene
    try:
        if "/" not in scene and not scene.endswith((".yaml", ".yml")) and builtin.is_file():
            return builtin
        found = path.is_file()
    except (OSError, ValueError) as exc:  # a NUL byte, a name too long for the file system
        msg = f"scene {scene!r}: not a usable file name ({exc})"
        raise CampaignError(msg) from None
    if not found:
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
    """What a case's scene is apart from its rotation rate and seed, as canonical JSON.

    As in :func:`scene_family`, the phases, the numerics and the output are
    left out: they say how a case is run (a branched case's short transient,
    a longer averaging, contact lists), not which drum and material it is.
    """
    data = scene.to_dict()
    for key in ("seed", "phases", "numerics", "output"):
        data.pop(key, None)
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
        An optional ``advise`` (``tolerance``, ``quantities``) then moves each
        case to the settings :func:`dem_cases.advisor.advise` gives it; those
        join the case's overrides.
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
            if not name.isprintable():
                msg = (f"campaign.groups[{index}]: a case would be named {name!r}, with a character that does not"
                       " print; sweep values that name a case in plain characters")
                raise CampaignError(msg)
            overrides = {**fixed, **point}
            source = f"campaign.groups[{index}] (case {name})"
            data = apply_overrides(base, overrides, source=source)
            try:
                scene = parse_scene(data, source=source)
                if "advise" in campaign:
                    request = campaign["advise"]
                    table = advice_table(request.get("table"), base_dir)
                    advice = advise(scene, request["tolerance"], request.get("quantities", DEFAULT_QUANTITIES),
                                    table=table)
                    overrides = {**overrides, **advice.overrides}
                    scene = parse_scene(apply_overrides(base, overrides, source=source), source=source)
            except SceneError as exc:
                raise SceneError(f"{exc} [scene {path}]") from None
            without_omega = {k: v for k, v in point.items() if k != "drum.omega"}
            label_of_series = series.setdefault(_series_key(scene), _case_name(f"{prefix}_{label}", without_omega))
            cases.append(Case(name=name, scene_path=path, overrides=overrides, scene=scene, series=label_of_series,
                              branch_from=group.get("branch_from")))
    names = [c.name for c in cases]
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        msg = f"campaign {prefix!r}: two cases would be named {repeated[0]!r}; give the groups distinct 'label's"
        raise CampaignError(msg)
    _check_branches(cases, campaign["groups"])
    return cases


def _check_branches(cases: list[Case], groups: list) -> None:
    """Refuse a ``branch_from`` that names no case, itself, a loop of branches, or other grains or another drum.

    A case may branch from a branched case (a chain of rates); the first of
    the chain turns its own fill.
    """
    by_name = {case.name: case for case in cases}
    for index, group in enumerate(groups):
        parent_name = group.get("branch_from")
        if parent_name is None:
            continue
        where = f"campaign.groups[{index}].branch_from"
        parent = by_name.get(parent_name)
        if parent is None:
            msg = f"{where}: {parent_name!r} is not a case of this campaign (its cases: {', '.join(sorted(by_name))})"
            raise CampaignError(msg)
        chain, ancestor = [], parent
        while ancestor is not None and ancestor.branch_from is not None:
            if ancestor.name in chain:
                msg = f"{where}: the branches {' <- '.join(chain)} come back to {ancestor.name!r}; one must turn its own fill"
                raise CampaignError(msg)
            chain.append(ancestor.name)
            ancestor = by_name.get(ancestor.branch_from)
        for case in cases:
            if case.branch_from != parent_name:
                continue
            if case.name == parent_name:
                raise CampaignError(f"{where}: case {case.name!r} cannot branch from itself")
            a, b = parent.scene, case.scene
            for field, mine, theirs in (("drum.radius", b.drum.radius, a.drum.radius),
                                        ("drum.thickness", b.drum.thickness, a.drum.thickness),
                                        ("drum.fill_fraction", b.drum.fill_fraction, a.drum.fill_fraction),
                                        ("grains.diameter_m", b.grains.diameter_m, a.grains.diameter_m),
                                        ("particle count", b.particle_count, a.particle_count)):
                if mine != theirs:
                    msg = (f"{where}: case {case.name!r} has {field} {mine!r} but {parent_name!r} has {theirs!r};"
                           " a branch keeps the grains and the drum")
                    raise CampaignError(msg)


def advice_table(table: str | None, base_dir: str | Path = ".") -> Path:
    """The tradeoff table a campaign's ``advise`` names: relative to `base_dir`, else to the drumflow checkout.

    ``None`` is the measured table (:data:`dem_cases.advisor.TABLE`). A
    relative path that is not under `base_dir` (the working directory) is
    looked for in the source checkout, so that a config of the repository,
    such as ``config/decide_advised.yaml``, runs in any ``--directory``.
    """
    if table is None:
        return TABLE
    path = Path(base_dir) / table
    checkout = Path(__file__).resolve().parents[2] / table
    return checkout if not path.exists() and checkout.exists() else path


def case_scene(scene_path: str | Path, overrides: Mapping[str, Any], name: str = "<case>") -> Scene:
    """The scene of one case: the scene file with the case's dotted fields set, validated.

    Raises
    ------
    SceneError
        Naming the case and the offending field.
    """
    data = apply_overrides(load_scene(scene_path).to_dict(), overrides, source=name)
    return parse_scene(data, source=f"case {name}")


def _field_path(parts) -> str:
    """A JSON-schema error path as the config's dotted field name, lists indexed: ``campaign.groups[0].scene``."""
    out = ""
    for part in parts:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out or "(top level)"


def _plain_data(value: Any, where: str = "") -> None:
    """Refuse what YAML can hold and a JSON config cannot: keys that are not strings, and non-finite numbers."""
    if isinstance(value, Mapping):
        for key, item in value.items():
            if not isinstance(key, str):
                msg = f"{where or '(top level)'}: key {key!r} is a {type(key).__name__}; field names are strings"
                raise CampaignError(msg)
            _plain_data(item, f"{where}.{key}" if where else key)
    elif isinstance(value, list):
        for index, item in enumerate(value):
            _plain_data(item, f"{where}[{index}]")
    elif isinstance(value, float) and not math.isfinite(value):
        msg = f"{where}: {value!r} is not a finite number"
        raise CampaignError(msg)


def _schema_validator():
    """A validator of :data:`CONFIG_SCHEMA` that fills in the schema's defaults, as Snakemake's ``validate`` does."""
    import jsonschema

    try:
        schema = yaml.safe_load(CONFIG_SCHEMA.read_text())
    except (OSError, yaml.YAMLError) as exc:
        msg = f"{CONFIG_SCHEMA}: cannot read the config schema ({exc})"
        raise CampaignError(msg) from None
    base = jsonschema.validators.validator_for(schema)
    check_properties = base.VALIDATORS["properties"]

    def properties_with_defaults(validator, properties, instance, subschema):
        if isinstance(instance, dict):
            for name, prop in properties.items():
                if isinstance(prop, dict) and "default" in prop:
                    instance.setdefault(name, copy.deepcopy(prop["default"]))
        yield from check_properties(validator, properties, instance, subschema)

    return jsonschema.validators.extend(base, {"properties": properties_with_defaults})(schema)


def check_campaign_config(config: Any, source: str = "", base_dir: str | Path = ".") -> dict:
    """Check a workflow config already read: the schema, then every case's scene.

    Parameters
    ----------
    config : mapping
        The config as read from YAML (Snakemake's ``config``).
    source : str
        What to call the config in messages (its path); messages start
        with it when given.
    base_dir : path-like
        Folder that relative scene paths start from (the workflow's working
        directory).

    Returns
    -------
    dict
        ``{"config": ..., "cases": ...}``: a copy of the config with the
        schema's defaults filled in, and the cases by name, in config order
        (:class:`Case`).

    Raises
    ------
    CampaignError
        One line naming the config and the first offending field: a key that
        is not a string, a non-finite number, a schema violation, an unknown
        scene, a case whose scene does not validate, or two cases of one
        name.
    """
    import jsonschema

    prefix = f"{source}: " if source else ""
    if not isinstance(config, Mapping):
        msg = f"{prefix}a config must be a mapping of blocks (campaign, dem, ...), got {type(config).__name__}"
        raise CampaignError(msg)
    data = copy.deepcopy(dict(config))
    try:
        _plain_data(data)
    except CampaignError as exc:
        raise CampaignError(f"{prefix}{exc}") from None
    validator = _schema_validator()
    error = jsonschema.exceptions.best_match(validator.iter_errors(data))
    if error is not None:
        message = " ".join(error.message.split())
        if len(message) > 300:
            message = message[:297] + "..."
        msg = f"{prefix}{_field_path(error.absolute_path)}: {message}"
        raise CampaignError(msg)
    try:
        cases = expand_campaign(data["campaign"], base_dir)
    except (SceneError, CampaignError) as exc:
        raise CampaignError(f"{prefix}{exc}") from None
    return {"config": data, "cases": {case.name: case for case in cases}}


def load_campaign_config(path: str | Path, base_dir: str | Path = ".") -> dict:
    """Read a workflow config file, check it against the schema and expand its cases.

    The YAML is read as Snakemake reads a ``--configfile`` (PyYAML's safe
    loader), so a config behaves here as in the workflow.

    Parameters
    ----------
    path : path-like
        A config YAML, e.g. ``config/smoke.yaml``.
    base_dir : path-like
        Folder that relative scene paths start from.

    Returns
    -------
    dict
        ``{"config": ..., "cases": ...}``, as :func:`check_campaign_config`.

    Raises
    ------
    CampaignError
        One line naming the file and the offending field (or the YAML error's
        line and column).

    Examples
    --------
    >>> checked = load_campaign_config(Path(__file__).parents[2] / "config" / "smoke.yaml")  # doctest: +SKIP
    >>> sorted(checked["cases"])  # doctest: +SKIP
    ['smoke_h10_omega0.02', 'smoke_h10_omega0.03', 'smoke_h10_omega0.04']
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        msg = f"{path}: cannot read the config ({exc})"
        raise CampaignError(msg) from None
    try:
        config = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f":{mark.line + 1}:{mark.column + 1}" if mark is not None else ""
        problem = " ".join(str(getattr(exc, "problem", None) or exc).split())
        raise CampaignError(f"{path}{where}: YAML syntax error: {problem}") from None
    return check_campaign_config(config, source=str(path), base_dir=base_dir)


def scene_family(scene_data: Mapping) -> str:
    """A short label for what a case's scene is apart from Omega, H, restitution, seed and numerical controls.

    Cases with the same label share grains (but for their restitution), drum
    walls and fill fraction: the independence claims and Eq. 17 compare
    cases within one family. The phases' durations and the numerics (time
    step, dump interval, packing used to size the fill) are left out: they
    say how a case is run, not what it is.
    """
    data = json.loads(json.dumps(scene_data, default=str))
    for key in ("seed", "phases", "numerics"):
        data.pop(key, None)
    for group, key in (("drum", "omega"), ("drum", "radius"), ("grains", "restitution")):
        data.get(group, {}).pop(key, None)
    return hashlib.sha1(json.dumps(data, sort_keys=True).encode()).hexdigest()[:8]
