r"""The scene: one rotating-drum case, validated on load.

A scene file is YAML with five groups and a seed::

    drum:      radius, thickness (grain diameters), fill_fraction,
               omega (sqrt(g/d)), end_walls (rotating | frictionless | periodic)
    grains:    diameter_m, density_kg_m3, youngs_modulus_pa,
               poisson_ratio, restitution, contact_model (optional:
               hertz, the default, or hooke)
    friction:  particle_particle, particle_drum, particle_end_wall, rolling
    numerics:  timestep_fraction (of the Rayleigh time), dump_interval,
               packing_fraction (optional)
    phases:    fill, transient, average
    seed:      integer
    output:    contacts (optional; default false)

``output`` is optional and holds what the run writes beyond the per-atom
dumps: ``contacts: true`` adds the grain-grain and end-wall contact lists
over the averaging phase (see ``docs/stress.md``). A scene without it, or
with ``contacts: false``, renders exactly the deck it rendered before the
group existed, and its ``scene.json`` omits the group.

Every field carries its unit in its name (``_m``, ``_kg_m3``, ``_pa``) or is
dimensionless by the project's convention: lengths in grain diameters d,
rates in sqrt(g/d). Durations are mappings with exactly one of ``seconds``
(simulated seconds) or ``revolutions`` (drum turns). ``phases.average`` may
instead ask for errors, ``{until_error: {gamma0: 0.03}, max: {seconds: 20}}``
(:class:`Average`).

:func:`load_scene` turns every way a file can be wrong (YAML syntax, an
unknown or duplicated key, a wrong type, a value out of range, a missing
field) into one :class:`~dem_cases.errors.SceneError` line naming the field,
the value received and what is allowed.
"""

import math
import re
from pathlib import Path
from typing import Annotated, Any, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from dem_cases import physics
from dem_cases.errors import SceneError

SCENES_DIR = Path(__file__).parent / "scenes"

MIN_GRAINS = 10
"""Fewest grains a scene may hold: fewer is not a bed (the 10 and 11 of the smallest runs slid on the wall)."""

PositiveFloat = Annotated[float, Field(gt=0)]
Friction = Annotated[float, Field(ge=0)]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True, frozen=True, allow_inf_nan=False)


class Duration(_Strict):
    """A span of simulated time: exactly one of `seconds` or `revolutions`."""

    seconds: PositiveFloat | None = None
    revolutions: PositiveFloat | None = None

    @model_validator(mode="after")
    def _exactly_one(self) -> "Duration":
        if (self.seconds is None) == (self.revolutions is None):
            msg = "give exactly one of 'seconds' or 'revolutions'"
            raise ValueError(msg)
        return self

    def to_seconds(self, omega_si: float) -> float:
        """The duration in simulated seconds, for a drum turning at `omega_si` rad/s."""
        if self.seconds is not None:
            return self.seconds
        return self.revolutions * 2.0 * math.pi / omega_si


class Drum(_Strict):
    """Drum geometry and drive, in grain diameters and sqrt(g/d)."""

    radius: float = Field(gt=0, description="H, drum radius (d)")
    thickness: float = Field(gt=1.0, description="W, gap between the end walls (d)")
    fill_fraction: float = Field(gt=0, lt=1, description="bed cross-section / drum cross-section")
    omega: float = Field(gt=0, description="rotation rate (sqrt(g/d)), counter-clockwise about +z")
    end_walls: Literal["rotating", "frictionless", "periodic"]


class Grains(_Strict):
    """Monodisperse spheres. SI, as the field names say."""

    diameter_m: PositiveFloat
    density_kg_m3: PositiveFloat
    youngs_modulus_pa: PositiveFloat
    poisson_ratio: float = Field(ge=0, lt=0.5)
    restitution: float = Field(gt=0, le=1)
    contact_model: Literal["hertz", "hooke"] | None = Field(
        default=None,
        description="normal contact law: hertz (the default) or hooke, a linear spring as stiff as Hertz's"
        " at the impact speed, so the time step bounds hold unchanged",
    )


class FrictionCoefficients(_Strict):
    """Sliding friction per contact kind, and optional rolling friction."""

    particle_particle: Friction
    particle_drum: Friction
    particle_end_wall: Friction | None = None
    rolling: Friction | None = None


class Numerics(_Strict):
    """Time step, output interval and the packing estimate behind the particle count."""

    timestep_fraction: float = Field(
        gt=0, le=physics.RAYLEIGH_BOUND, description="time step / Rayleigh time"
    )
    dump_interval: Duration
    packing_fraction: float | None = Field(
        default=None,
        gt=0.3,
        lt=0.74,
        description="volume fraction of the settled bed, used to size the fill;"
        " default: calibrated for end walls about 2.3 d apart",
    )
    neighbor_skin: float | None = Field(
        default=None,
        gt=0,
        le=2.0,
        description="neighbour-list skin (d); default dem_cases.physics.NEIGHBOR_SKIN (0.25);"
        " a big drum whose surface grains are fast rebuilds less often with a larger one",
    )

    @property
    def skin(self) -> float:
        """The neighbour-list skin (d): `neighbor_skin`, or the default."""
        return physics.NEIGHBOR_SKIN if self.neighbor_skin is None else self.neighbor_skin


ERROR_TARGETS = ("gamma0", "lam", "theta", "decay_length")
"""Quantities ``phases.average.until_error`` may name: the fitted shear rate, the Eq. 11 length, the flow
angle and the creep decay length."""

RelativeError = Annotated[float, Field(gt=0, lt=1)]


class Average(_Strict):
    """The averaging phase: a fixed span, or until the errors asked for are met.

    A fixed span is exactly one of `seconds` or `revolutions`, as for any
    :class:`Duration`. Instead, `until_error` names relative standard errors
    (``{gamma0: 0.03}``: gamma0's error at most 3% of gamma0) and `max` the
    longest the averaging may last: the run then checks its profile every
    `check_every` (default a tenth of `max`) and stops averaging once the
    profile is steady and every error named is met (``docs/dem.md``).
    """

    seconds: PositiveFloat | None = None
    revolutions: PositiveFloat | None = None
    until_error: dict[Literal[ERROR_TARGETS], RelativeError] | None = None
    max: Duration | None = None
    check_every: Duration | None = None

    @model_validator(mode="after")
    def _span_or_target(self) -> "Average":
        fixed = (self.seconds is not None) + (self.revolutions is not None)
        if self.until_error is None:
            if self.max is not None or self.check_every is not None:
                msg = "'max' and 'check_every' go with 'until_error'; a fixed span is 'seconds' or 'revolutions'"
                raise ValueError(msg)
            if fixed != 1:
                msg = "give exactly one of 'seconds' or 'revolutions', or 'until_error' with 'max'"
                raise ValueError(msg)
            return self
        if fixed:
            msg = "with 'until_error' the longest averaging is 'max': drop 'seconds' and 'revolutions'"
            raise ValueError(msg)
        if not self.until_error:
            msg = f"'until_error' names no quantity (allowed: {', '.join(ERROR_TARGETS)})"
            raise ValueError(msg)
        if self.max is None:
            msg = "'until_error' needs 'max', the longest the averaging may last"
            raise ValueError(msg)
        return self

    @property
    def stops_early(self) -> bool:
        """Whether the run stops averaging when its errors are met (`until_error`)."""
        return self.until_error is not None

    def to_seconds(self, omega_si: float) -> float:
        """The averaging in simulated seconds: the fixed span, or `max`."""
        if self.max is not None:
            return self.max.to_seconds(omega_si)
        if self.seconds is not None:
            return self.seconds
        return self.revolutions * 2.0 * math.pi / omega_si


class Phases(_Strict):
    """How long to fill and settle, to let the flow reach steady state, and to average."""

    fill: Duration
    transient: Duration
    average: Average


class Output(_Strict):
    """What the run writes beyond the per-atom dumps."""

    contacts: bool = Field(
        default=False,
        description="dump every grain-grain contact (compute pair/gran/local) and, with rotating end walls,"
        " every end-wall contact (compute wall/gran/local) over the averaging phase",
    )


class Scene(_Strict):
    """One validated rotating-drum case.

    Examples
    --------
    >>> scene = load_scene(SCENES_DIR / "smoke.yaml")
    >>> scene.drum.end_walls
    'rotating'
    """

    drum: Drum
    grains: Grains
    friction: FrictionCoefficients
    numerics: Numerics
    phases: Phases
    seed: int = Field(ge=0, lt=2**31)
    output: Output | None = None

    @property
    def writes_contacts(self) -> bool:
        """Whether the run dumps its contact lists (``output.contacts``)."""
        return self.output is not None and self.output.contacts

    @model_validator(mode="after")
    def _end_wall_friction(self) -> "Scene":
        walls = self.drum.end_walls
        mu = self.friction.particle_end_wall
        if walls == "rotating" and mu is None:
            msg = "friction.particle_end_wall is required when drum.end_walls is 'rotating'"
            raise ValueError(msg)
        if walls == "frictionless" and mu not in (None, 0.0):
            msg = (
                f"friction.particle_end_wall={mu!r} contradicts drum.end_walls='frictionless';"
                " allowed: 0 or omit it"
            )
            raise ValueError(msg)
        if walls == "periodic" and mu is not None:
            msg = (
                f"friction.particle_end_wall={mu!r} has no wall to act on when"
                " drum.end_walls is 'periodic'; omit it"
            )
            raise ValueError(msg)
        return self

    @property
    def impact_speed_si(self) -> float:
        """The fastest collision speed expected in the drum (m/s): :func:`dem_cases.physics.impact_speed_si`."""
        return physics.impact_speed_si(diameter_m=self.grains.diameter_m, drum_radius=self.drum.radius,
                                       omega=self.drum.omega)

    @property
    def contact_times(self) -> physics.ContactTimes:
        """The time step, Rayleigh time and Hertz time at the impact speed (all SI)."""
        g = self.grains
        return physics.contact_times(diameter_m=g.diameter_m, density_kg_m3=g.density_kg_m3,
                                     youngs_modulus_pa=g.youngs_modulus_pa, poisson_ratio=g.poisson_ratio,
                                     timestep_fraction=self.numerics.timestep_fraction,
                                     impact_speed_m_s=self.impact_speed_si)

    @property
    def packing_fraction(self) -> float:
        """The bed's volume fraction that sizes the fill: ``numerics.packing_fraction``, or the calibrated default."""
        if self.numerics.packing_fraction is not None:
            return self.numerics.packing_fraction
        return physics.default_packing_fraction(self.drum.end_walls)

    @property
    def particle_count(self) -> int:
        """Number of grains that fill the drum to ``drum.fill_fraction`` (:func:`dem_cases.physics.particle_count`)."""
        d = self.drum
        return physics.particle_count(packing=self.packing_fraction, thickness=d.thickness,
                                      fill_fraction=d.fill_fraction, radius=d.radius)

    @model_validator(mode="after")
    def _hertz_bound(self) -> "Scene":
        times = self.contact_times
        fraction = times.timestep_si / times.hertz_time_si
        if fraction > physics.HERTZ_BOUND:
            allowed = self.numerics.timestep_fraction * physics.HERTZ_BOUND / fraction
            msg = (
                f"numerics.timestep_fraction={self.numerics.timestep_fraction!r} gives a time step"
                f" of {fraction:.3f} Hertz contact times at the impact speed"
                f" {times.impact_speed_si:.3g} m/s; allowed: <= {allowed:.4g}"
                f" ({physics.HERTZ_BOUND} of the Hertz time)"
            )
            raise ValueError(msg)
        return self

    @model_validator(mode="after")
    def _fill_region_holds_a_grain(self) -> "Scene":
        # The fill drops whole grains into a cylinder one grain in from the drum
        # wall, keeping half a neighbour skin clear of each end wall; LIGGGHTS
        # stops at step 0 when that region is narrower than a grain (measured:
        # W = 1.1 d and H = 1.5 d stop, W = 1.25 d and H = 2 d run; docs/stability.md).
        drum = self.drum
        least = 1.0 + (0.0 if drum.end_walls == "periodic" else 2.0 * physics.END_WALL_CLEARANCE)
        if drum.thickness < least:
            region = drum.thickness - least + 1.0
            msg = (
                f"drum.thickness={drum.thickness!r} leaves a fill region {region:.3g} d wide between"
                f" {drum.end_walls} end walls, narrower than a grain, so the fill cannot place one;"
                f" allowed: >= {least:g}"
            )
            raise ValueError(msg)
        if drum.radius <= 1.5:
            msg = (
                f"drum.radius={drum.radius!r} leaves a fill region {2.0 * (drum.radius - 1.0):.3g} d across inside"
                " the drum, no wider than a grain, so the fill cannot place one; allowed: > 1.5"
            )
            raise ValueError(msg)
        return self

    @model_validator(mode="after")
    def _enough_grains(self) -> "Scene":
        # Measured: the smallest beds that ran (10 and 11 grains) slid on the wall
        # instead of turning with it; fewer is not a bed (docs/stability.md).
        if self.particle_count < MIN_GRAINS:
            msg = (
                f"drum.fill_fraction={self.drum.fill_fraction!r} fills the drum with {self.particle_count} grains;"
                f" allowed: a fill of at least {MIN_GRAINS} grains"
            )
            raise ValueError(msg)
        return self

    def to_dict(self) -> dict[str, Any]:
        """The resolved scene as plain data, with defaults filled in.

        The optional ``output`` group, ``grains.contact_model`` and the
        error target of ``phases.average`` are left out when the scene does
        not give them, so that scenes written before
        they existed keep their ``scene.json`` byte for byte.
        """
        data = self.model_dump(mode="json")
        if self.output is None:
            data.pop("output")
        if self.grains.contact_model is None:
            data["grains"].pop("contact_model")
        average = data["phases"]["average"]
        for key in ("until_error", "max", "check_every"):
            if average[key] is None:
                average.pop(key)
        return data


def _reject_duplicate_keys(loader: yaml.SafeLoader, node: yaml.MappingNode, deep: bool = False) -> dict:
    seen = set()
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=deep)
        if key in seen:
            mark = key_node.start_mark
            msg = f"duplicate key {key!r}"
            raise yaml.constructor.ConstructorError(None, None, msg, mark)
        seen.add(key)
    return loader.construct_mapping(node, deep=deep)


class _SceneLoader(yaml.SafeLoader):
    """SafeLoader that refuses a key given twice and reads ``5e6`` as a number.

    PyYAML follows YAML 1.1, where ``5.0e6`` (no sign on the exponent) is a
    string; physicists write moduli that way, so floats follow YAML 1.2 here.
    """


_SceneLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _reject_duplicate_keys)
_SceneLoader.yaml_implicit_resolvers = {
    key: [(tag, regexp) for tag, regexp in resolvers if tag != "tag:yaml.org,2002:float"]
    for key, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()
}
_SceneLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(
        r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
        |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
        |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
        |[-+]?\.(?:inf|Inf|INF)
        |\.(?:nan|NaN|NAN))$""",
        re.X,
    ),
    list("-+0123456789."),
)


def _allowed_keys(model: type[BaseModel], loc: tuple) -> list[str]:
    """The field names allowed at the mapping that holds `loc`."""
    for part in loc[:-1]:
        field = model.model_fields.get(part) if isinstance(part, str) else None
        if field is None:
            return []
        annotation = field.annotation
        candidates = getattr(annotation, "__args__", (annotation,))
        model = next((c for c in candidates if isinstance(c, type) and issubclass(c, BaseModel)), None)
        if model is None:
            return []
    return list(model.model_fields)


def _describe(error: dict) -> str:
    """One line for one pydantic error: the field, the value received and what is allowed."""
    loc = tuple(error["loc"])
    field = ".".join(str(part) if str(part).isprintable() else repr(part) for part in loc) or "(top level)"
    kind = error["type"]
    if loc and loc[-1] == "[key]":  # a mapping's key outside its allowed names
        where = ".".join(str(part) for part in loc[:-2])
        return f"{where}: unknown key {loc[-2]!r} ({error['msg'][0].lower()}{error['msg'][1:]})"
    if kind == "missing":
        return f"{field}: required field is missing"
    if kind == "extra_forbidden":
        allowed = ", ".join(_allowed_keys(Scene, loc)) or "none"
        return f"{field}: unknown key (allowed here: {allowed})"
    message = error["msg"].removeprefix("Value error, ")
    if kind == "value_error" and field != "(top level)" and not isinstance(error.get("input"), dict):
        return f"{field}={error['input']!r}: {message}"
    if kind == "value_error":
        return f"{field}: {message}" if field != "(top level)" else message
    return f"{field}={error['input']!r}: {message[0].lower()}{message[1:]}"


def parse_scene(data: Any, source: str = "<scene>") -> Scene:
    """Validate plain data as a :class:`Scene`.

    Parameters
    ----------
    data : mapping
        The scene, as loaded from YAML or JSON.
    source : str
        What to call the scene in error messages, usually its path.

    Raises
    ------
    SceneError
        One line naming the first offending field, the value and what is allowed.
    """
    if not isinstance(data, dict):
        msg = f"{source}: a scene must be a mapping of groups, got {type(data).__name__}"
        raise SceneError(msg)
    try:
        return Scene.model_validate(data)
    except ValidationError as exc:
        errors = exc.errors()
        more = f" (and {len(errors) - 1} more)" if len(errors) > 1 else ""
        raise SceneError(f"{source}: {_describe(errors[0])}{more}") from None


def load_scene(path: str | Path) -> Scene:
    """Read and validate a scene file.

    Parameters
    ----------
    path : path-like
        A YAML scene file, for example ``dem_cases/scenes/default.yaml``.

    Returns
    -------
    Scene

    Raises
    ------
    SceneError
        If the file is missing, is not valid YAML, or does not validate.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise SceneError(f"{path}: cannot read scene file ({exc.strerror})") from None
    except UnicodeDecodeError as exc:
        raise SceneError(f"{path}: not a text file in UTF-8 (byte {exc.start}: {exc.reason})") from None
    try:
        data = yaml.load(text, Loader=_SceneLoader)  # noqa: S506 - a SafeLoader subclass
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f":{mark.line + 1}:{mark.column + 1}" if mark is not None else ""
        problem = " ".join(str(getattr(exc, "problem", None) or exc).split())  # one line, as every refusal
        raise SceneError(f"{path}{where}: YAML syntax error: {problem}") from None
    return parse_scene(data, source=str(path))


def builtin_scene(name: str) -> Path:
    """The path of a scene shipped with drumflow, e.g. ``builtin_scene("smoke")``."""
    path = SCENES_DIR / f"{name}.yaml"
    if not path.is_file():
        known = ", ".join(sorted(p.stem for p in SCENES_DIR.glob("*.yaml")))
        raise SceneError(f"no built-in scene {name!r} (known: {known})")
    return path
