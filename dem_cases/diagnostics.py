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
"""

import math
from statistics import fmean, pstdev

from dem_cases import physics
from dem_cases.logs import Loop, ThermoRow


def _theta_deg(row: ThermoRow) -> float:
    return math.degrees(math.atan2(row.bed_x, -row.bed_y))


def compute_diagnostics(data: dict, rows: list[ThermoRow], loops: list[Loop], *,
                        resumed_from: list[int], wall_time_s: float, nprocs: int) -> dict:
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
    series = {key: [] for key in ("time", "kinetic_energy", "theta_deg", "fill_fraction", "wall_slip")}
    for row in live:
        distance = math.hypot(row.bed_x, row.bed_y) / d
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
        "timestep_fraction_rayleigh": derived["timestep_fraction_rayleigh"],
        "timestep_fraction_hertz": derived["timestep_fraction_hertz"],
        "particle_steps_per_second": particle_steps / loop_time if loop_time > 0 else 0.0,
        "liggghts_loop_time_s": loop_time,
        "wall_time_s": wall_time_s,
        "nprocs": nprocs,
        "steps_done": rows[-1].step,
        "steps_total": steps["total"],
        "resumed_from": resumed_from,
        "units": {
            "time": "sqrt(d/g), zero when the drum starts to turn",
            "kinetic_energy": "m g d per grain (translational)",
            "theta_deg": "degrees, from the bed centroid",
            "wall_slip": "mean tangential velocity within 1 d of the wall / (Omega H)",
        },
        "series": series,
    }

