r"""The physics checks of a finished run, from its thermo output.

Every thermo line carries the number of grains, their kinetic energy, the
centre of mass of the bed and the mean tangential velocity of the grains
whose centres lie within 1 d of the drum wall. From these:

- the free-surface angle: the centroid of a bed with a plane surface lies on
  the normal to that surface through the drum axis, so
  :math:`\theta = \operatorname{atan2}(\bar x, -\bar y)`, positive when the bed
  rises on the +x side, as it does in a drum turning counter-clockwise;
- the fill fraction, from the distance of the centroid to the axis
  (:func:`dem_cases.physics.fill_from_centroid`);
- the wall slip ratio, the grains' mean tangential velocity near the wall
  over :math:`\Omega H`: 1 for a bed carried without slip (slightly less,
  :math:`1 - 1/(2H)` or so, since the grain centres sit inside the wall).

Scalars are means over the averaging phase of the scene. The post-processing
picks its own steady window from the dumps; this one only checks the run.

It also owns the *measured* flow regime of a run (:func:`measure_flow_regime`),
named as :mod:`dem_cases.regimes` names the predicted one, from the same
series over the averaging phase:

- ``static``: theta rose at the drum's rate for the whole window, with no
  avalanche: the bed turned with the drum as a solid and never flowed;
- ``avalanching``: a sawtooth, theta rising at the drum's rate and dropping
  in discrete avalanches, found by the skewness of its increments and the
  fraction of time it rises rigidly;
- ``centrifuging``: the bed's centroid sits near the axis (the grains ride
  round on the wall);
- ``cataracting``: the centroid has moved towards the axis (grains in flight
  across the drum);
- ``rolling`` otherwise. The S-shaped surface of ``cascading`` is not seen in
  these series; ``benchmarks/stability.py`` measures it from the dumps.

and the flag ``slipping``, a bed that slides on the drum wall (wall slip
ratio under :data:`SLIPPING_RATIO`).

The thresholds were calibrated on real runs (``docs/stability.md``).
"""

import math
from dataclasses import asdict, dataclass, field
from statistics import fmean, pstdev

import numpy as np

from dem_cases import physics
from dem_cases.logs import Loop, ThermoRow


def _theta_deg(row: ThermoRow) -> float:
    return math.degrees(math.atan2(row.bed_x, -row.bed_y))


RATE_WINDOW = 8.0
"""Span (sqrt(d/g)) of the local straight-line fits that give theta's rate of change: 17 thermo lines."""

AVALANCHE_SKEWNESS = -0.5
"""Skewness of theta's rate of change below which the series is a sawtooth (slow rises, sudden drops)."""

AVALANCHE_RIGID_FRACTION = 0.4
"""Least fraction of the window in which theta rises at the drum's rate, for a sawtooth."""

RIGID_RATE_BAND = (0.5, 1.5)
"""Rate of rise of theta, over the drum's rate, counted as rising with the drum."""

STATIC_RIGID_FRACTION = 0.9
"""Fraction of the window rising with the drum, with no avalanche, beyond which the bed is static."""

AVALANCHE_MIN_DROP_DEG = 1.0
"""Smallest fall of theta (degrees) counted as one avalanche."""

CENTRIFUGING_RATIO = 0.3
"""Centroid distance from the axis, over that of the settled bed, below which the bed centrifuges."""

CATARACTING_RATIO = 0.85
"""Centroid distance ratio below which grains fly across the drum (cataracting)."""

SLIPPING_RATIO = 0.8
"""Wall slip ratio below which the bed slides on the drum wall (measured: a bed under 6 d deep)."""

MIN_WINDOW_SPANS = 3
"""Fewest spans of RATE_WINDOW in the averaging window for a regime to be measured at all."""


@dataclass(frozen=True)
class MeasuredRegime:
    """The flow regime a run showed over its averaging phase, and the numbers that decided it."""

    regime: str
    """``static``, ``avalanching``, ``rolling``, ``cataracting``, ``centrifuging`` or ``unresolved``."""
    reason: str
    """One line: why this regime, with the numbers."""
    measures: dict = field(default_factory=dict)
    flags: tuple[str, ...] = ()
    """``slipping``: the bed slides on the drum wall instead of turning with it."""

    def to_dict(self) -> dict:
        """Plain data for ``diagnostics.json``."""
        data = asdict(self)
        data["flags"] = list(self.flags)
        return data


def _empty_rise_statistics(spans: float) -> dict:
    return {"theta_rate_skewness": 0.0, "rigid_rise_fraction": 0.0, "avalanche_count": 0,
            "avalanche_drop_deg": 0.0, "spans": spans}


def theta_rise_statistics(time, theta_deg, omega: float, window: float = RATE_WINDOW) -> dict:
    r"""How theta(t) rises and falls: the sawtooth of discrete avalanches, or steady flow.

    Parameters
    ----------
    time : array_like of shape (n,)
        Times (sqrt(d/g)), increasing and evenly spaced (the thermo lines).
    theta_deg : array_like of shape (n,)
        Free-surface angle (degrees).
    omega : float
        Drum rotation rate (sqrt(g/d), > 0): theta rises at this rate, in
        rad per sqrt(d/g), while the bed turns with the drum.
    window : float
        Span (sqrt(d/g)) of the local straight-line fits that give the rate.

    Returns
    -------
    dict
        ``theta_rate_skewness``: skewness of the rate
        :math:`\dot\theta`; a sawtooth of slow rises and sudden drops gives a
        strongly negative value, steady noise about zero.
        ``rigid_rise_fraction``: fraction of the time the rate lies within
        :data:`RIGID_RATE_BAND` of :math:`\Omega`, theta rising with the
        drum. ``avalanche_count`` and ``avalanche_drop_deg``: the spells of
        theta falling faster than the drum turns whose fall (theta's range
        over the spell) exceeds :data:`AVALANCHE_MIN_DROP_DEG`, and their mean
        fall. ``spans``: the series' length in windows.

    Notes
    -----
    A two-valued rate, rising at :math:`\Omega` a fraction :math:`p` of the
    time and falling the rest, has skewness :math:`(1 - 2p)/\sqrt{p(1-p)}`:
    -1.5 for avalanches that take a fifth of the time, -0.5 for avalanches
    that take 38% of it. The local fits make
    the rate robust to the noise of single thermo lines.

    Examples
    --------
    >>> t = np.arange(0.0, 600.0, 0.5)
    >>> sawtooth = np.degrees(0.002 * (t % 100.0)) + 28.0
    >>> stats = theta_rise_statistics(t, sawtooth, omega=0.002)
    >>> stats["avalanche_count"], stats["theta_rate_skewness"] < -1
    (5, True)
    """
    t = np.asarray(time, dtype=np.float64)
    theta = np.radians(np.asarray(theta_deg, dtype=np.float64))
    if t.size < 3 or not t[-1] > t[0]:
        return _empty_rise_statistics(0.0)
    spacing = float((t[-1] - t[0]) / (t.size - 1))
    m = max(3, round(window / spacing) // 2 * 2 + 1)
    spans = float((t[-1] - t[0]) / window)
    if t.size < 2 * m:
        return _empty_rise_statistics(spans)
    # Local least-squares slope over m samples: a convolution with the centred times.
    offsets = (np.arange(m) - (m - 1) / 2.0) * spacing
    kernel = offsets[::-1] / np.sum(offsets**2)
    rate = np.convolve(theta, kernel, mode="valid")
    ratio = rate / omega
    spread = float(np.std(rate))
    skewness = float(np.mean((rate - rate.mean()) ** 3) / spread**3) if spread > 0 else 0.0
    low, high = RIGID_RATE_BAND
    rigid = float(np.mean((ratio > low) & (ratio < high)))
    falling = ratio < -1.0
    drops = []
    i = 0
    while i < falling.size:
        if not falling[i]:
            i += 1
            continue
        j = i
        while j + 1 < falling.size and falling[j + 1]:
            j += 1
        # The fits of this spell cover thermo lines i .. j + m - 1; the fall is theta's range over them.
        covered = theta[i:j + m]
        fall = math.degrees(float(np.max(covered) - np.min(covered)))
        if fall >= AVALANCHE_MIN_DROP_DEG:
            drops.append(fall)
        i = j + 1
    return {
        "theta_rate_skewness": skewness,
        "rigid_rise_fraction": rigid,
        "avalanche_count": len(drops),
        "avalanche_drop_deg": float(np.mean(drops)) if drops else 0.0,
        "spans": spans,
    }


def measure_flow_regime(time, theta_deg, centroid_distance, *, omega: float, settled_distance: float,
                        wall_slip: float | None = None) -> MeasuredRegime:
    """The flow regime of a run, from its theta and centroid series over the averaging phase.

    Parameters
    ----------
    time, theta_deg : array_like of shape (n,)
        The window's times (sqrt(d/g)) and free-surface angles (degrees).
    centroid_distance : array_like of shape (n,)
        Distance of the bed's centroid from the drum axis (d).
    omega : float
        Drum rotation rate (sqrt(g/d)).
    settled_distance : float
        The centroid's distance from the axis in the settled, level bed (d).
    wall_slip : float, optional
        The mean wall slip ratio over the window; below :data:`SLIPPING_RATIO`
        the run is flagged ``slipping``.

    Returns
    -------
    MeasuredRegime
        With ``measures`` holding :func:`theta_rise_statistics`, the
        ``centroid_distance_ratio`` (mean distance over the settled one),
        ``revolutions_averaged`` and, if given, ``wall_slip_ratio``.

    Examples
    --------
    >>> t = np.arange(0.0, 100.0, 0.5)
    >>> flat = 40.0 + 0.3 * np.sin(t)
    >>> measure_flow_regime(t, flat, np.full(t.size, 4.2), omega=0.03, settled_distance=4.2).regime
    'rolling'
    """
    t = np.asarray(time, dtype=np.float64)
    measures = theta_rise_statistics(t, theta_deg, omega)
    ratio = float(np.mean(centroid_distance) / settled_distance) if settled_distance > 0 and t.size else 0.0
    measures["centroid_distance_ratio"] = ratio
    measures["revolutions_averaged"] = float(omega * (t[-1] - t[0]) / (2.0 * math.pi)) if t.size else 0.0
    regime, reason = _classify(measures)
    flags = []
    if wall_slip is not None:
        measures["wall_slip_ratio"] = float(wall_slip)
        if regime != "centrifuging" and wall_slip < SLIPPING_RATIO:
            flags.append("slipping")
            reason += (f"; the bed slips on the drum wall (wall slip ratio {wall_slip:.2f} < {SLIPPING_RATIO}),"
                       " so it is not carried round as the model's drum boundary assumes")
    return MeasuredRegime(regime, reason, measures, tuple(flags))


def _classify(measures: dict) -> tuple[str, str]:
    skew, rigid, count = (measures["theta_rate_skewness"], measures["rigid_rise_fraction"],
                          measures["avalanche_count"])
    ratio = measures["centroid_distance_ratio"]
    if measures["spans"] < MIN_WINDOW_SPANS:
        return "unresolved", (f"the averaging window lasts {measures['spans']:.2g} spans of {RATE_WINDOW:g}"
                              f" sqrt(d/g); at least {MIN_WINDOW_SPANS} are needed to tell a sawtooth from steady flow")
    if ratio < CENTRIFUGING_RATIO:
        return "centrifuging", (f"the bed's centroid sits at {ratio:.2f} of its settled distance from the axis"
                                f" (< {CENTRIFUGING_RATIO}): the grains ride round on the wall")
    if ratio < CATARACTING_RATIO:
        return "cataracting", (f"the bed's centroid moved in to {ratio:.2f} of its settled distance from the axis"
                               f" (< {CATARACTING_RATIO}): grains fly across the drum")
    if rigid > STATIC_RIGID_FRACTION and count == 0:
        return "static", (f"theta rose with the drum {100 * rigid:.0f}% of the window and never fell: the bed"
                          " turned as a solid and did not flow")
    if skew < AVALANCHE_SKEWNESS and rigid > AVALANCHE_RIGID_FRACTION and count >= 1:
        return "avalanching", (f"theta is a sawtooth: it rose with the drum {100 * rigid:.0f}% of the window and"
                               f" fell in {count} avalanche(s) of {measures['avalanche_drop_deg']:.1f} deg"
                               f" (rate skewness {skew:.2f} < {AVALANCHE_SKEWNESS})")
    return "rolling", (f"theta held steady (rate skewness {skew:.2f}, rising with the drum {100 * rigid:.0f}% of"
                       f" the window) and the centroid stayed at {ratio:.2f} of its settled distance")


def predicted_flow_regime(scene: dict) -> dict:
    """The regime :mod:`dem_cases.regimes` predicted for the run's scene, beside the measured one.

    Parameters
    ----------
    scene : dict
        ``scene.json["scene"]``.

    Returns
    -------
    dict
        :meth:`dem_cases.regimes.Prediction.to_dict`; for a scene that does
        not validate (a run rendered outside the schema, as the stability
        benchmark does), ``regime`` is None and ``reason`` says why.
    """
    from dem_cases.errors import SceneError
    from dem_cases.regimes import predict_regime
    from dem_cases.spec import parse_scene

    try:
        return predict_regime(parse_scene(scene, source="scene.json")).to_dict()
    except SceneError as exc:
        return {"regime": None, "reason": f"not predicted: {exc}", "flags": [], "warnings": [], "numbers": {}}


def compute_diagnostics(data: dict, rows: list[ThermoRow], loops: list[Loop], *,
                        resumed_from: list[int], wall_time_s: float, nprocs: int,
                        cpu_time_s: float | None = None, end_step: int | None = None) -> dict:
    """Diagnostics of a run: time series and steady-state scalars.

    Parameters
    ----------
    data : dict
        The run folder's ``scene.json``.
    rows : list of ThermoRow
        Thermo lines of the whole run, increasing in step.
    loops : list of Loop
        The ``Loop time`` lines of the attempts.
    resumed_from : list of int
        Steps from which the run was resumed, if it was.
    wall_time_s : float
        Wall time of the last attempt (s).
    nprocs : int
        MPI processes of the last attempt.
    cpu_time_s : float, optional
        CPU seconds of the last attempt's LIGGGHTS processes, all ranks
        (written as ``cpu_time_s``; None when not measured).
    end_step : int, optional
        The step the run ended at (``steps_done``), when it stopped before
        its last step at the errors asked for; default the last thermo step.

    Returns
    -------
    dict
        JSON-ready; the keys are documented in ``docs/dem.md``.
    """
    derived = data["derived"]
    scene = data["scene"]
    steps = derived["steps"]
    d = derived["grain_diameter_si"]
    dt = derived["timestep_si"]
    time_unit = derived["time_unit_si"]
    energy_unit = derived["particle_mass_si"] * derived["gravity_si"] * d  # m g d per grain
    radius = derived["drum_radius"]
    fill_end = steps["fill"]
    average_start = steps["fill"] + steps["transient"]

    live = [row for row in rows if row.atoms > 0]
    series = {key: [] for key in ("time", "kinetic_energy", "theta_deg", "fill_fraction", "wall_slip",
                                  "centroid_distance")}
    for row in live:
        distance = math.hypot(row.bed_x, row.bed_y) / d
        series["centroid_distance"].append(distance)
        series["time"].append((row.step - fill_end) * dt / time_unit)
        series["kinetic_energy"].append(row.ke / (row.atoms * energy_unit))
        series["theta_deg"].append(_theta_deg(row))
        series["fill_fraction"].append(physics.fill_from_centroid(distance, drum_radius=radius))
        series["wall_slip"].append(row.wall_slip if row.step > fill_end else 0.0)

    steady = [i for i, row in enumerate(live) if row.step > average_start]
    rotating_atoms = {row.atoms for row in live if row.step >= fill_end}
    settled = [i for i, t in enumerate(series["time"]) if t <= 0.0]

    def mean(key: str) -> float:
        return fmean(series[key][i] for i in steady)

    def spread(key: str) -> float:
        return pstdev(series[key][i] for i in steady)

    settled_fill = series["fill_fraction"][settled[-1]]
    packing = derived.get("packing_fraction")  # absent in run folders rendered before it was recorded
    packing_for_fill = None
    if packing is not None and 0.0 < settled_fill < 1.0:
        packing_for_fill = physics.packing_for_fill(packing, radius=radius, requested=scene["drum"]["fill_fraction"],
                                                    settled=settled_fill)
    regime = measure_flow_regime([series["time"][i] for i in steady], [series["theta_deg"][i] for i in steady],
                                 [series["centroid_distance"][i] for i in steady], omega=data["derived"]["omega"],
                                 settled_distance=series["centroid_distance"][settled[-1]],
                                 wall_slip=mean("wall_slip"))
    particle_steps = sum(loop.atoms * loop.steps for loop in loops)
    loop_time = sum(loop.seconds for loop in loops)
    return {
        "atoms": max(rotating_atoms),
        "atoms_constant": len(rotating_atoms) == 1,
        "fill_fraction": mean("fill_fraction"),
        "fill_fraction_requested": scene["drum"]["fill_fraction"],
        "fill_fraction_settled": settled_fill,
        "packing_fraction_used": packing,
        "packing_fraction_for_fill": packing_for_fill,
        "kinetic_energy_settled": series["kinetic_energy"][settled[-1]],
        "wall_slip_ratio": mean("wall_slip"),
        "wall_slip_ratio_std": spread("wall_slip"),
        "theta_deg": mean("theta_deg"),
        "theta_std_deg": spread("theta_deg"),
        "steady_window": [series["time"][steady[0]], series["time"][steady[-1]]],
        "flow_regime": regime.regime,
        "flow_regime_reason": regime.reason,
        "flow_regime_flags": list(regime.flags),
        "flow_regime_measures": regime.measures,
        "flow_regime_predicted": predicted_flow_regime(scene),
        "timestep_fraction_rayleigh": derived["timestep_fraction_rayleigh"],
        "timestep_fraction_hertz": derived["timestep_fraction_hertz"],
        "particle_steps_per_second": particle_steps / loop_time if loop_time > 0 else 0.0,
        "liggghts_loop_time_s": loop_time,
        "wall_time_s": wall_time_s,
        "cpu_time_s": cpu_time_s,
        "nprocs": nprocs,
        "steps_done": rows[-1].step if end_step is None else end_step,
        "steps_total": steps["total"],
        "resumed_from": resumed_from,
        "units": {
            "time": "sqrt(d/g), zero when the drum starts to turn",
            "kinetic_energy": "m g d per grain (translational)",
            "theta_deg": "degrees, from the bed centroid",
            "wall_slip": "mean tangential velocity within 1 d of the wall / (Omega H)",
            "centroid_distance": "d, from the drum axis to the bed's centre of mass",
        },
        "series": series,
    }

