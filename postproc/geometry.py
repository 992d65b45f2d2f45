r"""Drum geometry, the free surface and the paper's surface frame.

This module owns the step from SI lab coordinates to the dimensionless frame
of Bonamy & Mills (EPL 2003, Fig. 1b):

1. :class:`DrumGeometry` holds the drum (axis, grain diameter, gravity,
   thickness, radius, nominal rotation rate), from a drumflow ``scene.json``
   (:meth:`DrumGeometry.from_scene`) or from explicit values for dumps made
   elsewhere (:meth:`DrumGeometry.from_flags`).
2. :meth:`DrumGeometry.to_plane` projects a frame onto the drum's
   cross-section in grain diameters: ``X`` horizontal, ``Y`` up (against
   gravity), ``A`` along the axis, with ``(X, Y, A)`` right-handed, so that a
   positive rotation rate is counter-clockwise in the ``(X, Y)`` plane.
3. :func:`find_free_surface` locates the free surface near the drum centre
   in that plane, robust to saltating grains, and returns a
   :class:`FreeSurface`: the angle theta, ``e_x`` tangent to the surface
   pointing downhill, ``e_z`` normal to it pointing out of the bed, and the
   surface's offset from the axis. Downhill comes from the tilt and gravity,
   never from the rotation sense.
4. :func:`fit_bed_rotation` measures the rigid rotation rate of the deep bed.

Units: lengths in grain diameters d, velocities in sqrt(g d), rotation rates
in sqrt(g/d). SI appears only in names ending in ``_si``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from drumflow_base.run_record import RunRecordError, read_scene
from postproc.dumps import DumpFrame
from postproc.errors import EmptyStripError, GeometryError, SurfaceNotFoundError
from postproc.kernels import sphere_slab_volume

AXES = {"x": 0, "y": 1, "z": 2}
STANDARD_GRAVITY_SI = 9.81


def _vector(value, name: str, size: int) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=np.float64).reshape(size)
    except (TypeError, ValueError) as exc:
        msg = f"{name}={value!r} must be {size} numbers"
        raise GeometryError(msg) from exc
    if not np.all(np.isfinite(arr)):
        msg = f"{name}={value!r} must be finite"
        raise GeometryError(msg)
    return arr


@dataclass(frozen=True)
class DrumGeometry:
    r"""A rotating drum, with the units that make a dump dimensionless.

    Parameters
    ----------
    grain_diameter_si : float
        The grain diameter d in m; the length unit.
    axis_point_si : sequence of 3 float
        A point on the drum axis, in m.
    axis : {"x", "y", "z"}
        The drum axis.
    gravity_direction : sequence of 3 float
        Direction of gravity (normalised here); it must not be along the axis.
    gravity_si : float
        Magnitude of gravity in m/s^2.
    thickness : float or None
        The drum thickness W along the axis (grain diameters), the sampling
        depth for the volume fraction. ``None``: measured from the grains.
    drum_radius : float or None
        The drum radius H (grain diameters). ``None``: measured from the grains.
    omega : float or None
        The nominal drum rotation rate in sqrt(g/d), positive when
        counter-clockwise about +axis; ``None`` if unknown.
    timestep_si : float or None
        The DEM time step in s; ``None`` if unknown (times then stay in steps).
    dump_columns : tuple of str or None
        Column names of old-layout binary dumps.
    source : str
        Where the geometry came from, for the sidecar.
    """

    grain_diameter_si: float
    axis_point_si: tuple[float, float, float] = (0.0, 0.0, 0.0)
    axis: str = "z"
    gravity_direction: tuple[float, float, float] = (0.0, -1.0, 0.0)
    gravity_si: float = STANDARD_GRAVITY_SI
    thickness: float | None = None
    drum_radius: float | None = None
    omega: float | None = None
    timestep_si: float | None = None
    dump_columns: tuple[str, ...] | None = None
    source: str = "flags"
    basis: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        d = self.grain_diameter_si
        if not (isinstance(d, (int, float)) and math.isfinite(d) and d > 0):
            msg = f"grain_diameter_si={d!r} must be a number > 0 (m)"
            raise GeometryError(msg)
        if self.axis not in AXES:
            msg = f"axis={self.axis!r} must be one of x, y, z"
            raise GeometryError(msg)
        if not (math.isfinite(self.gravity_si) and self.gravity_si > 0):
            msg = f"gravity_si={self.gravity_si!r} must be > 0 (m/s^2)"
            raise GeometryError(msg)
        for name in ("thickness", "drum_radius"):
            value = getattr(self, name)
            if value is not None and not (math.isfinite(value) and value > 0):
                msg = f"{name}={value!r} must be > 0 (grain diameters)"
                raise GeometryError(msg)
        if self.omega is not None and not math.isfinite(self.omega):
            msg = f"omega={self.omega!r} must be finite (sqrt(g/d))"
            raise GeometryError(msg)
        if self.timestep_si is not None and not (math.isfinite(self.timestep_si) and self.timestep_si > 0):
            msg = f"timestep_si={self.timestep_si!r} must be > 0 (s)"
            raise GeometryError(msg)
        point = _vector(self.axis_point_si, "axis_point_si", 3)
        g = _vector(self.gravity_direction, "gravity_direction", 3)
        axis_vec = np.zeros(3)
        axis_vec[AXES[self.axis]] = 1.0
        g_perp = g - np.dot(g, axis_vec) * axis_vec
        norm = float(np.linalg.norm(g_perp))
        if norm < 1e-6 * max(float(np.linalg.norm(g)), 1e-300):
            msg = (
                f"gravity_direction={tuple(g)} is along the drum axis {self.axis!r}; "
                "gravity must have a component across the axis"
            )
            raise GeometryError(msg)
        up = -g_perp / norm
        horizontal = np.cross(up, axis_vec)
        object.__setattr__(self, "axis_point_si", tuple(float(v) for v in point))
        object.__setattr__(self, "gravity_direction", tuple(float(v) for v in g / np.linalg.norm(g)))
        object.__setattr__(self, "basis", np.vstack([horizontal, up, axis_vec]))

    # -- units --------------------------------------------------------------

    @property
    def velocity_unit_si(self) -> float:
        """sqrt(g d) in m/s."""
        return math.sqrt(self.gravity_si * self.grain_diameter_si)

    @property
    def time_unit_si(self) -> float:
        """sqrt(d/g) in s."""
        return math.sqrt(self.grain_diameter_si / self.gravity_si)

    # -- construction ---------------------------------------------------------

    @classmethod
    def from_scene(cls, path: str | Path) -> DrumGeometry:
        """Read the geometry from a drumflow ``scene.json`` (or the run directory holding it).

        The file is read by :func:`drumflow_base.run_record.read_scene`; its
        ``derived`` block gives the grain diameter, gravity, drum axis, centre,
        radius, thickness, rotation rate, time step and dump columns. Only the
        grain diameter is required: gravity defaults to
        :data:`STANDARD_GRAVITY_SI`, the axis to z through the origin, gravity
        to -y, and the rotation rate comes from ``omega_si`` when ``omega``
        is absent.

        Raises
        ------
        GeometryError
            If the file is missing, is not JSON, or lacks a needed field,
            naming the file and the field.
        """
        try:
            record = read_scene(path, require=("grain_diameter_si",))
        except RunRecordError as exc:
            raise GeometryError(str(exc)) from None
        gravity_si = record.gravity_si or STANDARD_GRAVITY_SI
        d = record.grain_diameter_si
        omega = record.omega
        if omega is None and record.omega_si is not None:
            omega = record.omega_si * math.sqrt(d / gravity_si)
        return cls(
            grain_diameter_si=d,
            axis_point_si=record.drum_center_si or (0.0, 0.0, 0.0),
            axis=record.drum_axis or "z",
            gravity_direction=record.gravity_direction or (0.0, -1.0, 0.0),
            gravity_si=gravity_si,
            thickness=record.drum_thickness,
            drum_radius=record.drum_radius,
            omega=omega,
            timestep_si=record.timestep_si,
            dump_columns=record.dump_columns or None,
            source=str(record.path),
        )

    @classmethod
    def from_flags(
        cls,
        grain_diameter_si: float,
        center_si=(0.0, 0.0),
        axis: str = "z",
        gravity_direction=(0.0, -1.0, 0.0),
        thickness_si: float | None = None,
        drum_radius_si: float | None = None,
        omega_si: float | None = None,
        timestep_si: float | None = None,
        gravity_si: float = STANDARD_GRAVITY_SI,
        dump_columns=None,
    ) -> DrumGeometry:
        """Build the geometry from SI values, as the command-line flags give them.

        Parameters
        ----------
        grain_diameter_si : float
            Grain diameter d in m.
        center_si : sequence of 2 float
            The axis point's two coordinates across the axis, in xyz order
            (x, y for axis z; y, z for axis x; x, z for axis y), in m.
        axis : {"x", "y", "z"}
        gravity_direction : sequence of 3 float
        thickness_si, drum_radius_si : float or None
            Drum thickness and radius in m.
        omega_si : float or None
            Nominal rotation rate in rad/s, positive counter-clockwise about +axis.
        timestep_si : float or None
        gravity_si : float
        dump_columns : sequence of str or None
        """
        if axis not in AXES:
            msg = f"axis={axis!r} must be one of x, y, z"
            raise GeometryError(msg)
        c = _vector(center_si, "center", 2)
        point = np.zeros(3)
        others = [i for i in range(3) if i != AXES[axis]]
        point[others] = c
        if not (isinstance(grain_diameter_si, (int, float)) and grain_diameter_si > 0):
            msg = f"diameter={grain_diameter_si!r} must be > 0 (m)"
            raise GeometryError(msg)
        d = float(grain_diameter_si)
        time_unit = math.sqrt(d / gravity_si)
        return cls(
            grain_diameter_si=d,
            axis_point_si=tuple(point),
            axis=axis,
            gravity_direction=tuple(gravity_direction),
            gravity_si=gravity_si,
            thickness=None if thickness_si is None else thickness_si / d,
            drum_radius=None if drum_radius_si is None else drum_radius_si / d,
            omega=None if omega_si is None else omega_si * time_unit,
            timestep_si=timestep_si,
            dump_columns=None if dump_columns is None else tuple(dump_columns),
        )

    # -- projection -------------------------------------------------------------

    def to_plane(self, frame: DumpFrame) -> PlaneFrame:
        """Project a dump frame onto the cross-section, in grain diameters and sqrt(g d).

        Parameters
        ----------
        frame : DumpFrame

        Returns
        -------
        PlaneFrame
        """
        d = self.grain_diameter_si
        rel = (frame.positions_si - np.asarray(self.axis_point_si)) @ self.basis.T / d
        vel = frame.velocities_si @ self.basis.T / self.velocity_unit_si
        return PlaneFrame(
            X=rel[:, 0],
            Y=rel[:, 1],
            A=rel[:, 2],
            VX=vel[:, 0],
            VY=vel[:, 1],
            VA=vel[:, 2],
            radius=frame.radii_si / d,
            label=frame.label,
        )


@dataclass(frozen=True)
class PlaneFrame:
    """Grains of one frame in the cross-section plane, dimensionless.

    Attributes
    ----------
    X, Y, A : ndarray of shape (n,)
        Horizontal, upward and axial coordinates from the axis (grain diameters).
    VX, VY, VA : ndarray of shape (n,)
        Velocity components (sqrt(g d)).
    radius : ndarray of shape (n,)
        Grain radii (grain diameters).
    label : str
        The file and frame, for messages.
    """

    X: np.ndarray
    Y: np.ndarray
    A: np.ndarray
    VX: np.ndarray
    VY: np.ndarray
    VA: np.ndarray
    radius: np.ndarray
    label: str = ""

    @property
    def volume(self) -> np.ndarray:
        """Grain volumes (grain diameters cubed)."""
        return (4.0 / 3.0) * np.pi * self.radius**3

    @property
    def mass(self) -> np.ndarray:
        """Grain masses in units of the mass of a grain of diameter d (uniform density)."""
        return (2.0 * self.radius) ** 3

    def kinetic_energy(self) -> float:
        """Mean translational kinetic energy per grain, in units of m_d g d."""
        v2 = self.VX**2 + self.VY**2 + self.VA**2
        return float(np.mean(0.5 * self.mass * v2))


@dataclass(frozen=True)
class FreeSurface:
    r"""The free surface near the drum centre, and the paper's frame built on it.

    Attributes
    ----------
    theta : float
        Angle of the surface to the horizontal, in radians (> 0).
    tangent : ndarray of shape (2,)
        ``e_x`` in the ``(X, Y)`` plane: along the surface, pointing downhill.
    normal : ndarray of shape (2,)
        ``e_z``: normal to the surface, pointing out of the bed.
    offset : float
        Signed distance of the surface line from the drum axis along
        ``e_z`` (grain diameters; > 0 when the surface is above the axis).
    n_columns : int
        Number of surface columns used in the line fit.
    residual : float
        RMS distance of the column surface heights from the line (grain diameters).
    """

    theta: float
    tangent: np.ndarray
    normal: np.ndarray
    offset: float
    n_columns: int = 0
    residual: float = 0.0

    @property
    def theta_deg(self) -> float:
        """theta in degrees."""
        return math.degrees(self.theta)

    @property
    def downhill_sign(self) -> int:
        """+1 if downhill is towards +X, -1 if towards -X."""
        return 1 if self.tangent[0] > 0 else -1

    @property
    def origin(self) -> np.ndarray:
        """The foot of the perpendicular from the axis onto the surface, ``(X, Y)``."""
        return self.offset * self.normal

    def coordinates(self, X, Y):
        """Surface-frame coordinates ``(x, z)``: along ``e_x`` and depth along ``e_z``, z = 0 at the surface."""
        X = np.asarray(X)
        Y = np.asarray(Y)
        x = self.tangent[0] * X + self.tangent[1] * Y
        z = self.normal[0] * X + self.normal[1] * Y - self.offset
        return x, z

    def components(self, VX, VY):
        """Velocity components ``(v_x, v_z)`` along ``e_x`` and ``e_z``."""
        VX = np.asarray(VX)
        VY = np.asarray(VY)
        return self.tangent[0] * VX + self.tangent[1] * VY, self.normal[0] * VX + self.normal[1] * VY

    @classmethod
    def from_angle(cls, slope_angle: float, offset: float, n_columns: int = 0, residual: float = 0.0) -> FreeSurface:
        """Build from the signed slope angle of the line (radians, counter-clockwise from +X) and the offset."""
        t = np.array([math.cos(slope_angle), math.sin(slope_angle)])
        if t[1] > 0 or (t[1] == 0 and t[0] < 0):
            t = -t  # downhill: along gravity, -Y
        n = np.array([-t[1], t[0]])
        if n[1] < 0:
            n = -n  # out of the bed: up
        return cls(abs(math.atan2(-t[1], abs(t[0]))), t, n, float(offset), n_columns, residual)


def _row_median(values, mask, fallback):
    """Median of each row over the entries where `mask` holds; `fallback` where none do."""
    ordered = np.sort(np.where(mask, values, np.inf), axis=1)
    n = mask.sum(axis=1)
    rows = np.arange(values.shape[0])
    lo = ordered[rows, np.maximum(n - 1, 0) // 2]
    hi = ordered[rows, np.minimum(n // 2, values.shape[1] - 1)]
    return np.where(n > 0, 0.5 * (lo + hi), fallback)


def _last_true(mask):
    """Index of the last True along axis 1, or -1."""
    rev = mask[:, ::-1]
    idx = mask.shape[1] - 1 - np.argmax(rev, axis=1)
    return np.where(rev.any(axis=1), idx, -1)


def _top_of_dense_run(dense, start: int, gap: int):
    """Last index of the dense run that holds `start`, bridging dips shorter than `gap` bins.

    Going up from inside the bed, a dip below the threshold shorter than
    `gap` bins is noise in the bed; a longer one separates the bed from
    grains flying above it. Returns None if the run reaches the top.
    """
    n = dense.size
    pos = start
    while True:
        rest = dense[pos:]
        if rest.all():
            return None
        first_gap = pos + int(np.argmin(rest))
        after = dense[first_gap:]
        if not after.any():
            return first_gap - 1 if first_gap > 0 else None
        resume = first_gap + int(np.argmax(after))
        if resume - first_gap >= gap:
            return first_gap - 1 if first_gap > 0 else None
        pos = resume
        if pos >= n:
            return None


def _column_surfaces(u, h, radius, volume_scale, edges, bin_width, min_grains):
    """Surface heights of columns: where the smoothed volume fraction falls to half its value below.

    u, h : coordinates along and across the current surface estimate.
    Returns (centres, heights) of the columns that gave a crossing.
    """
    n_col = edges.size - 1
    col = np.floor((u - edges[0]) / (edges[1] - edges[0])).astype(np.int64)
    inside = (col >= 0) & (col < n_col)
    if np.count_nonzero(inside) == 0:
        return np.zeros(0), np.zeros(0)
    h, radius, col = h[inside], radius[inside], col[inside]
    r_max = float(radius.max())
    lo = float(h.min() - r_max) - bin_width
    hi = float(h.max() + r_max) + bin_width
    n_bins = int(math.ceil((hi - lo) / bin_width)) + 1
    span = int(math.ceil(2 * r_max / bin_width)) + 2
    first = np.floor((h - r_max - lo) / bin_width).astype(np.int64)
    k = first[:, None] + np.arange(span)[None, :]
    z_lo = lo + k * bin_width - h[:, None]
    vol = sphere_slab_volume(z_lo, z_lo + bin_width, radius[:, None])
    keep = (k >= 0) & (k < n_bins)
    flat = (col[:, None] * n_bins + k)[keep]
    grid = np.bincount(flat, weights=vol[keep], minlength=n_col * n_bins).reshape(n_col, n_bins)
    grid *= volume_scale
    counts = np.bincount(col, minlength=n_col)
    # 1 d running mean along the column.
    width = max(1, int(round(1.0 / bin_width)))
    csum = np.cumsum(np.concatenate([np.zeros((n_col, width)), grid], axis=1), axis=1)
    smooth = (csum[:, width:] - csum[:, :-width]) / width
    heights_axis = lo + (np.arange(n_bins) + 1.0 - 0.5 * width) * bin_width
    top = smooth.max(axis=1)
    usable = (counts >= min_grains) & (top > 0)
    # First pass: half of the column's bulk value. Then half of the value
    # 1-3 d below that surface, so that a dilated flowing layer does not
    # pull the surface down. The crossing is the top of the dense run that
    # holds the column's densest bin.
    threshold = 0.5 * _row_median(smooth, smooth >= 0.2 * top[:, None], 0.0)
    start = np.argmax(smooth, axis=1)
    gap = max(1, int(round(1.0 / bin_width)))
    height = np.full(n_col, np.nan)
    for _pass in range(2):
        for c in np.nonzero(usable)[0]:
            j = _top_of_dense_run(smooth[c] >= threshold[c], int(start[c]), gap)
            if j is None:
                usable[c] = False
                continue
            s0, s1 = smooth[c, j], smooth[c, j + 1]
            frac = (s0 - threshold[c]) / (s0 - s1) if s0 != s1 else 0.5
            height[c] = heights_axis[j] + frac * bin_width
        if _pass == 1:
            break
        hh = np.where(usable, height, 0.0)[:, None]
        below = (heights_axis[None, :] > hh - 3.0) & (heights_axis[None, :] < hh - 1.0)
        threshold = np.where(usable, 0.5 * _row_median(smooth, below, 2.0 * threshold), threshold)
    centres = 0.5 * (edges[:-1] + edges[1:])
    return centres[usable], height[usable]


def find_free_surface(
    plane: PlaneFrame,
    thickness: float,
    fit_half_length: float,
    column_width: float = 2.0,
    bin_width: float = 0.25,
    min_columns: int = 3,
    max_iterations: int | None = None,
    initial: FreeSurface | None = None,
    band: float = 6.0,
) -> FreeSurface:
    r"""Locate the free surface near the drum centre in one frame.

    The surface is where the volume fraction, smoothed over 1 d, falls to half
    of its value 1-3 d below the surface (found by first using half of the
    column's bulk value), at the highest such crossing in the column. It is
    found in columns of width `column_width` along the current surface
    estimate, out to `fit_half_length` on either side of the centre, and a
    straight line is fitted through the column surface points by total least
    squares, with outliers (beyond 3 scaled MADs) dropped. Starting from
    horizontal columns, or from `initial` (the previous frame's surface), the
    frame is rotated onto the new line and the search repeated until the
    angle changes by less than 1e-3 rad.

    Saltating grains above the surface do not move it: a lone grain in a
    column of 2 d x W raises the smoothed volume fraction by about 0.1, far
    below the threshold.

    Parameters
    ----------
    plane : PlaneFrame
        The frame in the cross-section plane.
    thickness : float
        Drum thickness W (grain diameters), for the column volume.
    fit_half_length : float
        Half-length of the fitted stretch of surface (grain diameters).
    column_width : float
        Column width along the surface (grain diameters).
    bin_width : float
        Resolution of the column profiles (grain diameters).
    min_columns : int
        Fewer usable columns than this is a failure.
    max_iterations : int, optional
        Default 5 from scratch, 2 from an initial estimate (the per-frame
        noise of the angle is far above what more iterations would refine).
    initial : FreeSurface, optional
        Starting estimate.
    band : float
        Once an estimate exists, only grains within this distance of it are
        looked at (grain diameters).

    Returns
    -------
    FreeSurface

    Raises
    ------
    SurfaceNotFoundError
        If fewer than `min_columns` columns show a surface; the message names
        the frame.
    """
    if not (fit_half_length > 0 and column_width > 0 and thickness > 0):
        msg = "fit_half_length, column_width and thickness must be > 0 (grain diameters)"
        raise ValueError(msg)
    n_col = max(min_columns, int(round(2 * fit_half_length / column_width)))
    edges = np.linspace(-0.5 * n_col * column_width, 0.5 * n_col * column_width, n_col + 1)
    volume_scale = 1.0 / (column_width * thickness * bin_width)
    X, Y, radius = plane.X, plane.Y, plane.radius
    if initial is None:
        tangent, normal, offset = np.array([1.0, 0.0]), np.array([0.0, 1.0]), None
    else:
        tangent, normal, offset = initial.tangent, initial.normal, initial.offset
    surface = None
    if max_iterations is None:
        max_iterations = 5 if initial is None else 2
    for _ in range(max_iterations):
        u = tangent[0] * X + tangent[1] * Y
        h = normal[0] * X + normal[1] * Y
        if offset is not None:
            near = np.abs(h - offset) <= band
            u, h, r = u[near], h[near], radius[near]
        else:
            r = radius
        centres, heights = _column_surfaces(u, h, r, volume_scale, edges, bin_width, min_grains=3)
        if centres.size < min_columns:
            if offset is not None and surface is None and initial is not None:
                # The starting estimate was poor: start again from scratch.
                tangent, normal, offset, initial = np.array([1.0, 0.0]), np.array([0.0, 1.0]), None, None
                continue
            msg = (
                f"{plane.label}: no free surface found ({centres.size} of {n_col} columns near the "
                f"drum centre show one; at least {min_columns} are needed)"
            )
            raise SurfaceNotFoundError(msg)
        points = centres[:, None] * tangent[None, :] + heights[:, None] * normal[None, :]
        keep = np.ones(centres.size, dtype=bool)
        for _pass in range(2):
            mean = points[keep].mean(axis=0)
            _, _, vt = np.linalg.svd(points[keep] - mean, full_matrices=False)
            direction = vt[0]
            perp = np.array([-direction[1], direction[0]])
            resid = (points - mean) @ perp
            mad = 1.4826 * np.median(np.abs(resid[keep] - np.median(resid[keep])))
            new_keep = np.abs(resid) <= max(3.0 * mad, 0.5)
            if new_keep.sum() < min_columns or np.array_equal(new_keep, keep):
                break
            keep = new_keep
        slope_angle = math.atan2(direction[1], direction[0])
        candidate = FreeSurface.from_angle(slope_angle, 0.0)
        offset = float(mean @ candidate.normal)
        rms = float(np.sqrt(np.mean(resid[keep] ** 2)))
        candidate = FreeSurface(candidate.theta, candidate.tangent, candidate.normal, offset, int(keep.sum()), rms)
        cross = tangent[0] * candidate.tangent[1] - tangent[1] * candidate.tangent[0]
        change = abs(math.asin(min(1.0, max(-1.0, cross))))
        surface = candidate
        tangent, normal = candidate.tangent, candidate.normal
        if change < 1e-3:
            break
    return surface


def fit_bed_rotation(plane: PlaneFrame, selection: np.ndarray, surface: FreeSurface | None = None) -> float:
    r"""Rigid rotation rate of the selected grains about the drum axis.

    Without a `surface` (the default in :mod:`postproc.profiles`), the full
    least-squares fit of :math:`\mathbf v = \Omega\,\hat{\mathbf a}
    \times \mathbf r` to the in-plane velocities, weighted by mass:

    .. math:: \Omega = \frac{\sum_i m_i (X_i V_{Y,i} - Y_i V_{X,i})}{\sum_i m_i (X_i^2 + Y_i^2)}

    With a `surface`, only the velocity components normal to it are fitted:

    .. math:: \Omega = \frac{\sum_i m_i \sigma_i v_{z,i}}{\sum_i m_i \sigma_i^2},
       \qquad \sigma_i = (\hat{\mathbf a} \times \mathbf r_i) \cdot \mathbf e_z = \mp x_i

    A creep velocity along e_x that depends on depth, as in the bed below a
    surface flow, leaves this untouched, whereas it adds
    :math:`\sum m (\hat{\mathbf a}\times\mathbf r)\cdot\mathbf e_x\, c(z) / \sum m r^2`
    to the full fit: the e_x component of a rigid rotation is
    :math:`\Omega (z + z_0)` at every x, the same for all grains at one
    depth, so it cannot be told apart from creep.

    Parameters
    ----------
    plane : PlaneFrame
    selection : ndarray of bool, shape (n,)
        The grains to fit (the deep bed).
    surface : FreeSurface, optional
        Fit only the components normal to this surface.

    Returns
    -------
    float
        Omega in sqrt(g/d), positive counter-clockwise about +axis.

    Raises
    ------
    EmptyStripError
        If the selection is empty.
    """
    if not np.any(selection):
        msg = f"{plane.label}: no deep-bed grains to fit the bed rotation to"
        raise EmptyStripError(msg)
    m = plane.mass[selection]
    X, Y = plane.X[selection], plane.Y[selection]
    VX, VY = plane.VX[selection], plane.VY[selection]
    if surface is None:
        return float(np.sum(m * (X * VY - Y * VX)) / np.sum(m * (X * X + Y * Y)))
    nx, ny = surface.normal
    sigma = -Y * nx + X * ny
    vz = VX * nx + VY * ny
    denominator = float(np.sum(m * sigma * sigma))
    if denominator <= 0:
        msg = f"{plane.label}: the deep-bed grains lie on one line across the surface; no rotation to fit"
        raise EmptyStripError(msg)
    return float(np.sum(m * sigma * vz) / denominator)


def strip_sampled_width(z, offset: float, half_width: float, drum_radius: float | None):
    """Width of the strip ``|x| <= a`` that lies inside the drum, at depth `z`.

    Parameters
    ----------
    z : ndarray
        Depth below the surface (grain diameters).
    offset : float
        Surface offset from the axis (grain diameters).
    half_width : float
        Strip half-width a (grain diameters).
    drum_radius : float or None
        Drum radius H; ``None`` means no wall correction (width 2a everywhere).

    Returns
    -------
    ndarray
        ``2 min(a, sqrt(H^2 - (z + offset)^2))``, 0 outside the drum.
    """
    z = np.asarray(z, dtype=np.float64)
    if drum_radius is None:
        return np.full_like(z, 2.0 * half_width)
    r2 = drum_radius**2 - (z + offset) ** 2
    chord = np.sqrt(np.clip(r2, 0.0, None))
    return 2.0 * np.minimum(half_width, chord)
