"""A picture of one frame: the drum cross-section, grains coloured by speed, the surface and the strip.

The report shows one per case, so that a reader can see the regime (rolling,
the flowing layer at the surface, the bed turning with the drum) and where the
profiles were measured.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from postproc.dumps import DumpFrame
from postproc.errors import SettingsError
from postproc.geometry import DrumGeometry, find_free_surface
from postproc.profiles import ProfileSettings, measure_drum


def plot_snapshot(
    frame: DumpFrame,
    geometry: DrumGeometry,
    path: str | Path,
    settings: ProfileSettings | None = None,
    speed_range: tuple[float, float] | None = None,
    dpi: int = 150,
) -> dict:
    """Draw the drum cross-section of one frame to a PNG file, written atomically.

    The grains are drawn as discs of their true size, coloured by speed
    |v| in sqrt(g d) on a logarithmic scale, so that the flowing layer and
    the slowly turning bed both show. The detected free surface, the
    sampling strip ``|x| <= a`` down to the wall, the drum wall and the
    axes e_x (downhill) and e_z are drawn on top.

    Parameters
    ----------
    frame : DumpFrame
    geometry : DrumGeometry
    path : path-like
        Output PNG.
    settings : ProfileSettings, optional
        For the strip half-width and the surface search.
    speed_range : (float, float), optional
        Colour range of the speed (sqrt(g d)); default from the data.
    dpi : int

    Returns
    -------
    dict
        theta_deg, surface offset, drum radius and the frame's label.
    """
    from matplotlib.figure import Figure
    from matplotlib.collections import EllipseCollection
    from matplotlib.patches import Circle
    from matplotlib.colors import LogNorm

    from drumflow_base.io import atomic_open

    settings = settings or ProfileSettings()
    if Path(path).suffix.lower() != ".png":
        msg = f"{path}: the snapshot must be a .png file"
        raise SettingsError(msg)
    plane = geometry.to_plane(frame)
    radius, _, thickness, _ = measure_drum(plane, geometry, frame.header.boundary)
    if thickness is None:
        axis_index = "xyz".index(geometry.axis)
        thickness = (frame.header.box_hi_si[axis_index] - frame.header.box_lo_si[axis_index]) / geometry.grain_diameter_si
    surface = find_free_surface(
        plane, thickness, settings.fit_half_length or 0.5 * radius, column_width=settings.column_width
    )
    speed = np.sqrt(plane.VX**2 + plane.VY**2 + plane.VA**2)
    if speed_range is None:
        top = float(np.max(speed)) if speed.size else 1.0
        speed_range = (max(top * 1e-4, 1e-6), max(top, 1e-5))
    fig = Figure(figsize=(6.4, 6.0), layout="constrained")
    ax = fig.subplots()
    order = np.argsort(plane.A)  # draw the far grains first
    discs = EllipseCollection(
        2 * plane.radius[order],
        2 * plane.radius[order],
        np.zeros(order.size),
        units="xy",
        offsets=np.column_stack([plane.X[order], plane.Y[order]]),
        offset_transform=ax.transData,
        cmap="viridis",
        norm=LogNorm(*speed_range),
        linewidths=0.2,
        edgecolors="k",
    )
    discs.set_array(np.clip(speed[order], *speed_range))
    ax.add_collection(discs)
    phi = np.linspace(0, 2 * math.pi, 361)
    ax.plot(radius * np.cos(phi), radius * np.sin(phi), color="0.3", lw=1.5)
    t, n, origin = surface.tangent, surface.normal, surface.origin
    s = np.linspace(-radius, radius, 2)
    ax.plot(origin[0] + s * t[0], origin[1] + s * t[1], color="C3", lw=1.2, label="free surface")
    a = settings.strip_half_width
    depth = radius + surface.offset
    corners = [(-a, 1.0), (a, 1.0), (a, -depth), (-a, -depth), (-a, 1.0)]
    xs = [origin[0] + u * t[0] + (v) * n[0] for u, v in corners]
    ys = [origin[1] + u * t[1] + (v) * n[1] for u, v in corners]
    (strip_line,) = ax.plot(xs, ys, color="C1", lw=1.2, ls="--", label=f"strip |x| <= {a:g} d")
    wall = Circle((0.0, 0.0), radius, transform=ax.transData, fill=False, edgecolor="none")
    ax.add_patch(wall)
    strip_line.set_clip_path(wall)  # the strip is sampled inside the drum only
    arrow = 0.25 * radius
    ax.annotate("", xy=(origin[0] + arrow * t[0], origin[1] + arrow * t[1]), xytext=tuple(origin),
                arrowprops=dict(arrowstyle="->", color="C3", lw=1.5))
    ax.annotate("", xy=(origin[0] + arrow * n[0], origin[1] + arrow * n[1]), xytext=tuple(origin),
                arrowprops=dict(arrowstyle="->", color="C3", lw=1.5))
    ax.text(origin[0] + 1.1 * arrow * t[0], origin[1] + 1.1 * arrow * t[1], "$e_x$", color="C3")
    ax.text(origin[0] + 1.1 * arrow * n[0], origin[1] + 1.1 * arrow * n[1], "$e_z$", color="C3")
    lim = 1.05 * radius
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    ax.set_aspect("equal")
    ax.set_xlabel("horizontal (d)")
    ax.set_ylabel("up (d)")
    ax.set_title(f"step {frame.step}: theta = {surface.theta_deg:.1f} deg", fontsize=10)
    ax.legend(loc="upper left", fontsize=8, framealpha=0.8)
    cbar = fig.colorbar(discs, ax=ax, shrink=0.8)
    cbar.set_label("speed |v| (sqrt(g d))")
    with atomic_open(path, "wb") as handle:
        fig.savefig(handle, format="png", dpi=dpi)
    return {
        "theta_deg": surface.theta_deg,
        "surface_offset": surface.offset,
        "drum_radius": radius,
        "frame": frame.label,
    }
