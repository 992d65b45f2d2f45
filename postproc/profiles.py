r"""Depth profiles at the drum centre: volume fraction, velocity and granular temperature.

This module owns the coarse-graining. :func:`coarse_grain` takes dump frames
and a :class:`~postproc.geometry.DrumGeometry` and returns a
:class:`DepthProfile`, in three passes:

1. **Each frame** (:func:`analyse_frame`): project onto the cross-section,
   find the free surface and theta (:func:`~postproc.geometry.find_free_surface`),
   fit the bed's rigid rotation rate to the deep grains
   (:func:`~postproc.geometry.fit_bed_rotation`: deeper than ``deep_depth``
   below the surface and more than ``wall_clearance`` from the drum wall),
   record the kinetic energy, and keep the grains near the strip.
2. **The window** (:mod:`postproc.steady`): MSER on the kinetic-energy and
   theta series picks the first frame; blocks are sized from the
   autocorrelation time. The sidecar's ``steady`` (true or false) and
   ``steady_reason`` (null, or one line with the numbers) say whether the run
   reached a steady state within the frames read and the window holds enough
   correlation times.
3. **The profiles**: in the strip :math:`|x| \le a` about the centre, each
   grain's volume is spread over depth by the kernel
   (:mod:`postproc.kernels`), giving per bin and frame the grain volume
   :math:`\sum_i q_{ij}`, the momenta :math:`\sum_i q_{ij} v_i` (mass
   weighting, uniform grain density) and the grain count. Over the window:

   .. math::

      \nu_j = \frac{\sum_t \sum_i q_{ij}}{\sum_t S_j W}, \qquad
      v_j = \frac{\sum_t \sum_i q_{ij} v_{x,i}}{\sum_t \sum_i q_{ij}}, \qquad
      T_j = \frac{\sum_t \sum_i q_{ij} |\mathbf{v}_i - \bar{\mathbf{v}}(z_i)|^2}{3 \sum_t \sum_i q_{ij}}

   where :math:`S_j` is the kernel-averaged width of the strip inside the
   drum (the wall correction) and :math:`W` the thickness. The velocity
   relative to the bed subtracts each frame's measured rigid rotation
   :math:`\Omega_\mathrm{bed}\,\hat{\mathbf a}\times\mathbf r` grain by grain;
   the temperature uses the fluctuation about that relative mean profile
   interpolated at each grain's own depth, so neither the mean shear across a
   bin nor the rotation's variation along the strip counts as temperature.
   Standard errors come from block averaging.

Units: z in grain diameters (z = 0 at the surface, negative in the bed),
velocities in sqrt(g d) (positive downhill), temperature in g d, rotation
rates in sqrt(g/d).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np
import pandas as pd

from drumflow_base.profile_table import PROFILE_COLUMNS
from drumflow_base.stats import json_safe
from postproc.dumps import DumpFrame, expand_dump_paths, read_dumps, scan_dumps
from postproc.errors import EmptyStripError, SettingsError
from postproc.geometry import (
    DrumGeometry,
    FreeSurface,
    PlaneFrame,
    find_free_surface,
    fit_bed_rotation,
    strip_sampled_width,
)
from postproc.kernels import KERNELS, make_kernel, spread_to_bins
from postproc.steady import SteadyWindow, block_mean, block_ratio, find_steady_window

#: The CSV's leading columns, in this order (the contract with :mod:`model`).
PROFILE_COLUMNS = PROFILE_COLUMNS
#: Columns that follow them.
CSV_EXTRA_COLUMNS = ("velocity_z", "velocity_z_err", "temperature_err", "velocity_rel_nominal", "velocity_rel_nominal_err")

SURFACE_REFERENCES = ("frame", "mean")
ROTATION_FITS = ("torque", "normal")

# Grains this far beyond the strip edge are kept in pass 1, so that the strip
# can be re-cut about the window's mean surface.
_STRIP_MARGIN = 3.0


@dataclass(frozen=True)
class ProfileSettings:
    """How the profiles are measured (lengths in grain diameters).

    Parameters
    ----------
    strip_half_width : float
        a: grains with ``|x| <= a`` about the centre are sampled.
    kernel : {"heaviside", "gaussian"}
    kernel_width : float
        Bin width (heaviside) or standard deviation (gaussian).
    spacing : float or None
        Spacing of the output depths; default `kernel_width`.
    deep_depth : float or None
        Grains deeper than this below the surface define the bed's rigid
        rotation, and bins deeper than this set the noise floor; default
        half the bed depth at the centre.
    wall_clearance : float
        Grains closer than this to the drum wall are left out of the
        rotation fit (they slip against the wall).
    fit_half_length : float or None
        Half-length of the surface stretch fitted for theta; default half
        the drum radius.
    column_width : float
        Width of the surface-finding columns.
    surface_reference : {"frame", "mean"}
        ``"frame"``: each frame's z is measured from its own surface;
        ``"mean"``: from the window's mean surface (a fixed Eulerian frame).
    z_top : float
        Highest output depth above the surface.
    start_frame, stop_frame : int or None
        Override the automatic window (frame indices in time order).
    n_blocks : int or None
        Override the automatic number of blocks.
    rotation_fit : {"torque", "normal"}
        Fit the bed rotation to both in-plane velocity components of the deep
        grains (the rigid-body least squares), or only to the components
        normal to the surface, which creep along it cannot bias (see
        :func:`~postproc.geometry.fit_bed_rotation` and docs/postproc.md for
        what each gives on a real drum).
    """

    strip_half_width: float = 3.0
    kernel: str = "heaviside"
    kernel_width: float = 0.5
    spacing: float | None = None
    deep_depth: float | None = None
    wall_clearance: float = 1.5
    fit_half_length: float | None = None
    column_width: float = 2.0
    surface_reference: str = "frame"
    z_top: float = 2.0
    start_frame: int | None = None
    stop_frame: int | None = None
    n_blocks: int | None = None
    rotation_fit: str = "torque"

    def __post_init__(self) -> None:
        positive = ["strip_half_width", "kernel_width", "column_width"]
        optional_positive = ["spacing", "deep_depth", "fit_half_length"]
        for name in positive + optional_positive:
            value = getattr(self, name)
            if value is None and name in optional_positive:
                continue
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                msg = f"{name}={value!r} must be a number > 0 (grain diameters)"
                raise SettingsError(msg)
        for name in ("wall_clearance", "z_top"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                msg = f"{name}={value!r} must be a number >= 0 (grain diameters)"
                raise SettingsError(msg)
        if self.kernel not in KERNELS:
            msg = f"kernel={self.kernel!r} must be one of {', '.join(KERNELS)}"
            raise SettingsError(msg)
        if self.rotation_fit not in ROTATION_FITS:
            msg = f"rotation_fit={self.rotation_fit!r} must be one of {', '.join(ROTATION_FITS)}"
            raise SettingsError(msg)
        if self.surface_reference not in SURFACE_REFERENCES:
            msg = f"surface_reference={self.surface_reference!r} must be one of {', '.join(SURFACE_REFERENCES)}"
            raise SettingsError(msg)
        for name in ("start_frame", "stop_frame"):
            value = getattr(self, name)
            if value is not None and not (isinstance(value, int) and value >= 0):
                msg = f"{name}={value!r} must be an integer >= 0"
                raise SettingsError(msg)
        if self.n_blocks is not None and not (isinstance(self.n_blocks, int) and self.n_blocks >= 2):
            msg = f"n_blocks={self.n_blocks!r} must be an integer >= 2"
            raise SettingsError(msg)

    @property
    def bin_spacing(self) -> float:
        """The output spacing."""
        return self.kernel_width if self.spacing is None else self.spacing


@dataclass(frozen=True)
class FrameRecord:
    """What pass 1 keeps of one frame.

    Attributes
    ----------
    index, step : int
        Position in the sequence and time step.
    label : str
        File and frame, for messages.
    surface : FreeSurface
    omega_ccw : float
        Fitted rigid rotation rate of the deep bed, counter-clockwise about +axis (sqrt(g/d)).
    n_deep : int
        Grains in the rotation fit.
    kinetic_energy : float
        Mean kinetic energy per grain (m_d g d).
    strip : PlaneFrame
        Grains within the strip plus a margin.
    """

    index: int
    step: int
    label: str
    surface: FreeSurface
    omega_ccw: float
    n_deep: int
    kinetic_energy: float
    strip: PlaneFrame = field(repr=False)

    @property
    def bed_omega(self) -> float:
        """The bed rotation rate in the sense that lifts the bed on the uphill side (> 0 when rolling)."""
        return -self.surface.downhill_sign * self.omega_ccw


def measure_drum(plane: PlaneFrame, geometry: DrumGeometry, boundary: str):
    """Drum radius and thickness (grain diameters), from the geometry or, failing that, from the grains.

    Parameters
    ----------
    plane : PlaneFrame
        One frame's grains in the drum's plane.
    geometry : DrumGeometry
        The drum as known from its scene; its ``drum_radius`` and
        ``thickness`` are used when given.
    boundary : str
        The dump's boundary flags (``"f f p"``): a periodic axis has no
        thickness of its own (None; the caller takes the box length).

    Returns
    -------
    tuple
        ``(radius, radius_source, thickness, thickness_source)``, the sources
        saying where each number came from.
    """
    if geometry.drum_radius is not None:
        radius, radius_source = geometry.drum_radius, "given"
    else:
        radius = float(np.max(np.hypot(plane.X, plane.Y) + plane.radius))
        radius_source = "estimated from the outermost grain"
    if geometry.thickness is not None:
        thickness, thickness_source = geometry.thickness, "given"
    else:
        flags = boundary.split()
        axis_index = "xyz".index(geometry.axis)
        periodic = len(flags) == 3 and flags[axis_index].startswith("p")
        if periodic:
            thickness, thickness_source = None, "box"
        else:
            thickness = float(np.max(plane.A + plane.radius) - np.min(plane.A - plane.radius))
            thickness_source = "estimated from the grains' extent along the axis"
    return radius, radius_source, thickness, thickness_source


def analyse_frame(
    frame: DumpFrame,
    geometry: DrumGeometry,
    settings: ProfileSettings,
    drum_radius: float,
    thickness: float,
    initial: FreeSurface | None = None,
) -> FrameRecord:
    """Pass 1 on one frame: surface, bed rotation, kinetic energy and the strip's grains.

    Parameters
    ----------
    frame : DumpFrame
    geometry : DrumGeometry
    settings : ProfileSettings
    drum_radius, thickness : float
        H and W (grain diameters).
    initial : FreeSurface, optional
        A starting estimate of the surface (the previous frame's).

    Returns
    -------
    FrameRecord

    Raises
    ------
    SurfaceNotFoundError
        If no surface is found.
    EmptyStripError
        If the strip holds no grains below the surface, or the deep bed is empty.
    """
    plane = geometry.to_plane(frame)
    fit_half = settings.fit_half_length or 0.5 * drum_radius
    surface = find_free_surface(plane, thickness, fit_half, column_width=settings.column_width, initial=initial)
    x, z = surface.coordinates(plane.X, plane.Y)
    deep_depth = settings.deep_depth or 0.5 * (drum_radius + surface.offset)
    r_axis = np.hypot(plane.X, plane.Y)
    deep = (z < -deep_depth) & (r_axis < drum_radius - settings.wall_clearance)
    if not np.any(deep):
        msg = (
            f"{frame.label}: no grains deeper than {deep_depth:.3g} d below the surface and "
            f"{settings.wall_clearance:.3g} d from the wall, to fit the bed rotation to (lower --deep-depth)"
        )
        raise EmptyStripError(msg)
    omega_ccw = fit_bed_rotation(plane, deep, surface if settings.rotation_fit == "normal" else None)
    a = settings.strip_half_width
    if not np.any((np.abs(x) <= a) & (z < 0)):
        msg = f"{frame.label}: the strip |x| <= {a:g} d at the drum centre holds no grains below the surface"
        raise EmptyStripError(msg)
    keep = np.abs(x) <= a + _STRIP_MARGIN
    strip = PlaneFrame(
        plane.X[keep], plane.Y[keep], plane.A[keep], plane.VX[keep], plane.VY[keep], plane.VA[keep],
        plane.radius[keep], frame.label,
    )
    return FrameRecord(
        index=frame.index,
        step=frame.step,
        label=frame.label,
        surface=surface,
        omega_ccw=omega_ccw,
        n_deep=int(np.count_nonzero(deep)),
        kinetic_energy=plane.kinetic_energy(),
        strip=strip,
    )


@dataclass(frozen=True)
class DepthProfile:
    r"""Time-averaged depth profiles at the drum centre, with their standard errors.

    Arrays have shape ``(n_bins,)`` unless noted; depths in grain diameters
    (z = 0 at the free surface, negative into the bed), velocities in
    sqrt(g d) along e_x (positive downhill), temperature in g d.

    Attributes
    ----------
    bin_edges : ndarray of shape (n_bins + 1,)
    bin_centers : ndarray
        The depths z of the rows.
    velocity, velocity_err : ndarray
        Mass-weighted mean v_x in the lab frame.
    velocity_rel, velocity_rel_err : ndarray
        v_x minus each frame's measured rigid rotation of the bed.
    velocity_rel_nominal, velocity_rel_nominal_err : ndarray or None
        v_x minus the nominal drum rotation (when known), for comparison.
    velocity_z, velocity_z_err : ndarray
        Mass-weighted mean v_z (lab frame).
    volume_fraction, volume_fraction_err : ndarray
    temperature, temperature_err : ndarray
        (1/3) of the mass-weighted velocity variance about the local mean.
    n_samples : ndarray of int
        Grain centres counted in each bin over the window (grain-frames).
    metadata : dict
        Everything the sidecar JSON holds (theta, window, settings, ...).
    time_series : dict of str to ndarray
        Per-frame step, time, theta, kinetic energy, bed rotation and surface offset.
    """

    bin_edges: np.ndarray
    bin_centers: np.ndarray
    velocity: np.ndarray
    velocity_err: np.ndarray
    velocity_rel: np.ndarray
    velocity_rel_err: np.ndarray
    velocity_z: np.ndarray
    velocity_z_err: np.ndarray
    volume_fraction: np.ndarray
    volume_fraction_err: np.ndarray
    temperature: np.ndarray
    temperature_err: np.ndarray
    n_samples: np.ndarray
    velocity_rel_nominal: np.ndarray | None
    velocity_rel_nominal_err: np.ndarray | None
    metadata: dict
    time_series: dict

    @property
    def z(self) -> np.ndarray:
        """The depths of the rows (same as `bin_centers`)."""
        return self.bin_centers

    @property
    def theta_deg(self) -> float:
        """Time-averaged surface angle in degrees."""
        return self.metadata["theta_deg"]

    @property
    def bed_omega(self) -> float:
        """Measured bed rotation rate (sqrt(g/d))."""
        return self.metadata["bed_omega"]

    @property
    def noise_floor(self) -> float:
        """The velocity below which the relative velocity is not resolved (sqrt(g d))."""
        return self.metadata["noise_floor"]

    def to_dataframe(self) -> pd.DataFrame:
        """The CSV table: :data:`PROFILE_COLUMNS` first, then the extra columns."""
        data = {
            "z": self.bin_centers,
            "velocity": self.velocity,
            "velocity_err": self.velocity_err,
            "volume_fraction": self.volume_fraction,
            "volume_fraction_err": self.volume_fraction_err,
            "temperature": self.temperature,
            "n_samples": self.n_samples.astype(np.int64),
            "velocity_rel": self.velocity_rel,
            "velocity_rel_err": self.velocity_rel_err,
            "velocity_z": self.velocity_z,
            "velocity_z_err": self.velocity_z_err,
            "temperature_err": self.temperature_err,
        }
        if self.velocity_rel_nominal is not None:
            data["velocity_rel_nominal"] = self.velocity_rel_nominal
            data["velocity_rel_nominal_err"] = self.velocity_rel_nominal_err
        return pd.DataFrame(data)

    def sidecar(self) -> dict:
        """The sidecar JSON content: metadata plus the per-frame time series."""
        out = dict(self.metadata)
        out["time_series"] = {k: (None if v is None else [json_safe(x) for x in v]) for k, v in self.time_series.items()}
        return out

    def write(self, csv_path: str | Path) -> tuple[Path, Path]:
        """Write the CSV and its sidecar ``<stem>.json``, each atomically.

        The sidecar is written first and removed again if the CSV fails, so a
        CSV on disk always has its sidecar.

        Returns
        -------
        (Path, Path)
            The CSV and JSON paths.
        """
        import json

        from drumflow_base.profile_table import write_profile_table

        csv_path = Path(csv_path)
        if csv_path.suffix == ".json":
            msg = f"{csv_path}: the output must not end in .json"
            raise SettingsError(msg)
        text = self.to_dataframe().to_csv(index=False, float_format="%.10g", lineterminator="\n")
        sidecar = json.dumps(self.sidecar(), indent=2, allow_nan=False) + "\n"
        return write_profile_table(csv_path, text, sidecar)


def noise_floor(z, velocity_rel, velocity_rel_err, deep_depth: float, *, wall_rows: float = 1.5) -> dict:
    r"""The velocity below which the creep is not resolved.

    Two limits, and the floor is the larger:

    * statistical: the median standard error of ``velocity_rel`` in the rows
      deeper than `deep_depth`;
    * systematic: what the bed's residual motion leaves. The relative
      velocity stops decaying where the creep dies out, because the bed does
      not turn exactly rigidly (the grains near the drum wall slip and lag)
      and because of the noise. The creep counts as dead from the shallower
      of two depths: where the RMS of :math:`v_\mathrm{rel}` over a 2 d
      window (the rows within 1 d) is least, and the first depth below the
      velocity peak where :math:`v_\mathrm{rel} \le 0`. The floor is the
      larger of that least RMS and the median of :math:`|v_\mathrm{rel}|`
      over the rows from there down to `wall_rows` above the deepest row.
      The median matters in a large drum, where the residual is smooth and
      changes sign: the window's RMS then vanishes at the crossing (1.7e-7
      against a residual near 1e-5 at H = 75 d).

    Parameters
    ----------
    z, velocity_rel, velocity_rel_err : ndarray of shape (n,)
        The profile rows (grain diameters, sqrt(g d)).
    deep_depth : float
        Depth below which rows count as deep (grain diameters).
    wall_rows : float
        Depth (d) above the deepest row left out of the median: the grains
        there slip against the drum wall.

    Returns
    -------
    dict
        ``noise_floor``, ``statistical``, ``systematic`` (sqrt(g d)) and
        ``depth``, where the creep dies out (grain diameters).

    Examples
    --------
    A creep decaying over 1 d onto a smooth residual of 1e-5 that changes
    sign: the floor is the residual, not its value at the crossing.

    >>> z = np.arange(-74.75, 0.0, 0.5)
    >>> v = 2.0 * np.exp(z) + 1e-5 * np.sin(z / 10.0)
    >>> floor = noise_floor(z, v, np.full(z.size, 1e-8), deep_depth=37.0)
    >>> bool(5e-6 < floor["systematic"] < 1e-5)
    True
    """
    z = np.asarray(z, dtype=np.float64)
    signed = np.asarray(velocity_rel, dtype=np.float64)
    v = np.abs(signed)
    err = np.asarray(velocity_rel_err, dtype=np.float64)
    deep = z < -deep_depth
    if np.count_nonzero(deep) < 2:
        deep = z <= np.quantile(z, 0.25)
    statistical = float(np.median(err[deep]))
    below = np.nonzero(z < 0)[0]
    zb, vb = z[below], v[below]
    window_rms = np.array([np.sqrt(np.mean(vb[np.abs(zb - zc) <= 1.0 + 1e-9] ** 2)) for zc in zb])
    k = int(np.argmin(window_rms))
    systematic, depth = float(window_rms[k]), float(zb[k])
    # The creep has died out by the least window RMS, or where v_rel first
    # turns negative below its peak, whichever is shallower.
    order = np.argsort(zb)[::-1]  # from the top down
    top_down = signed[below][order]
    peak = int(np.argmax(top_down))
    negative = np.flatnonzero(top_down[peak:] <= 0.0)
    end = max(depth, float(zb[order][peak + negative[0]])) if negative.size else depth
    residual = (zb <= end) & (zb >= z.min() + wall_rows)
    if residual.any():
        systematic = max(systematic, float(np.median(vb[residual])))
    return {"noise_floor": max(statistical, systematic), "statistical": statistical, "systematic": systematic, "depth": end}


def _mean_surface(records: Sequence[FrameRecord]) -> FreeSurface:
    t = np.mean([r.surface.tangent for r in records], axis=0)
    angle = math.atan2(t[1], t[0])
    offset = float(np.mean([r.surface.offset for r in records]))
    return FreeSurface.from_angle(angle, offset, n_columns=0, residual=0.0)


def coarse_grain(
    frames: Iterable[DumpFrame],
    geometry: DrumGeometry,
    settings: ProfileSettings | None = None,
    provenance: dict | None = None,
    progress: Callable[[int], None] | None = None,
) -> DepthProfile:
    """Measure the depth profiles at the drum centre from dump frames.

    Parameters
    ----------
    frames : iterable of DumpFrame
        In time order (as :func:`~postproc.dumps.read_dumps` yields them).
    geometry : DrumGeometry
    settings : ProfileSettings, optional
    provenance : dict, optional
        Extra entries for the sidecar (reader, files).
    progress : callable, optional
        Called with the number of frames analysed so far.

    Returns
    -------
    DepthProfile

    Raises
    ------
    SurfaceNotFoundError, EmptyStripError, SteadyStateError, DumpFormatError
        Naming the file and frame where it applies.
    """
    settings = settings or ProfileSettings()
    kernel = make_kernel(settings.kernel, settings.kernel_width)
    records: list[FrameRecord] = []
    drum_radius = thickness = None
    sources: dict = {}
    for frame in frames:
        if drum_radius is None:
            plane = geometry.to_plane(frame)
            drum_radius, r_src, thickness, t_src = measure_drum(plane, geometry, frame.header.boundary)
            if thickness is None:
                axis_index = "xyz".index(geometry.axis)
                box = frame.header.box_hi_si[axis_index] - frame.header.box_lo_si[axis_index]
                thickness = box / geometry.grain_diameter_si
                t_src = "periodic box length along the axis"
            sources = {"drum_radius": r_src, "drum_thickness": t_src}
        initial = records[-1].surface if records else None
        records.append(analyse_frame(frame, geometry, settings, drum_radius, thickness, initial))
        if progress is not None:
            progress(len(records))
    if not records:
        raise EmptyStripError("no frames to analyse")

    theta_series = np.array([r.surface.theta_deg for r in records])
    ke_series = np.array([r.kinetic_energy for r in records])
    window = find_steady_window(
        ke_series,
        theta_series,
        start=settings.start_frame,
        stop=settings.stop_frame,
        n_blocks=settings.n_blocks,
    )
    used = records[window.start : window.stop]
    return _profiles_from_records(records, used, window, kernel, geometry, settings, drum_radius, thickness, sources, provenance)


@dataclass
class _Sums:
    """Per-frame, per-bin sums of one pass over the window."""

    vol: np.ndarray
    sampled: np.ndarray
    mom_x: np.ndarray
    mom_z: np.ndarray
    rel: np.ndarray
    nom_x: np.ndarray | None
    counts: np.ndarray
    cache: list


def _accumulate(used, omegas, kernel, settings, centers, edges, drum_radius, thickness, omega_nominal_ccw, mean_surface):
    a = settings.strip_half_width
    dz = settings.bin_spacing
    n_bins = centers.size
    n_used = len(used)
    sums = _Sums(
        vol=np.zeros((n_used, n_bins)),
        sampled=np.zeros((n_used, n_bins)),
        mom_x=np.zeros((n_used, n_bins)),
        mom_z=np.zeros((n_used, n_bins)),
        rel=np.zeros((3, n_used, n_bins)),
        nom_x=np.zeros((n_used, n_bins)) if omega_nominal_ccw is not None else None,
        counts=np.zeros(n_bins, dtype=np.int64),
        cache=[],
    )
    for k, rec in enumerate(used):
        surface = mean_surface or rec.surface
        s = rec.strip
        x, z = surface.coordinates(s.X, s.Y)
        inside = np.abs(x) <= a
        if not np.any(inside):
            msg = f"{rec.label}: the strip |x| <= {a:g} d holds no grains"
            raise EmptyStripError(msg)
        z = z[inside]
        X, Y = s.X[inside], s.Y[inside]
        vx, vz = surface.components(s.VX[inside], s.VY[inside])
        omega = omegas[k]
        rx, rz = surface.components(-omega * Y, omega * X)
        rel_x, rel_z, rel_a = vx - rx, vz - rz, s.VA[inside]
        grain, b, q = spread_to_bins(kernel, z, s.radius[inside], centers, dz)
        sums.vol[k] = np.bincount(b, q, n_bins)
        sums.mom_x[k] = np.bincount(b, q * vx[grain], n_bins)
        sums.mom_z[k] = np.bincount(b, q * vz[grain], n_bins)
        sums.rel[0, k] = np.bincount(b, q * rel_x[grain], n_bins)
        sums.rel[1, k] = np.bincount(b, q * rel_z[grain], n_bins)
        sums.rel[2, k] = np.bincount(b, q * rel_a[grain], n_bins)
        if sums.nom_x is not None:
            nx, _ = surface.components(-omega_nominal_ccw * Y, omega_nominal_ccw * X)
            sums.nom_x[k] = np.bincount(b, q * (vx - nx)[grain], n_bins)
        idx = np.floor((z - edges[0]) / dz).astype(np.int64)
        ok = (idx >= 0) & (idx < n_bins)
        sums.counts += np.bincount(idx[ok], minlength=n_bins)
        width = kernel.average(lambda zz, off=surface.offset: strip_sampled_width(zz, off, a, drum_radius), centers)
        sums.sampled[k] = width * thickness
        sums.cache.append((z, rel_x, rel_z, rel_a, grain, b, q))
    return sums


def _profiles_from_records(records, used, window: SteadyWindow, kernel, geometry, settings, drum_radius, thickness, sources, provenance):
    dz = settings.bin_spacing
    offsets = np.array([r.surface.offset for r in used])
    z_low = -(drum_radius + float(offsets.max()))
    lo = int(math.floor(z_low / dz))
    hi = int(math.ceil(settings.z_top / dz))
    edges = dz * np.arange(lo, hi + 1, dtype=np.float64)
    centers = 0.5 * (edges[:-1] + edges[1:])
    n_bins = centers.size
    n_used = len(used)
    nb = window.n_blocks
    mean_surface = _mean_surface(used) if settings.surface_reference == "mean" else None
    omega_nominal_ccw = geometry.omega

    def rows_of(vol, sampled):
        blocks = np.array_split(np.arange(n_used), nb)
        block_vol = np.stack([vol[idx].sum(axis=0) for idx in blocks])
        block_sampled = np.stack([sampled[idx].sum(axis=0) for idx in blocks])
        valid = np.all(block_vol > 0, axis=0) & np.all(block_sampled > 0, axis=0)
        # The rows are the run of valid bins through the surface: above it
        # they stop at the first bin that some block leaves empty.
        surface_bin = int(np.searchsorted(centers, 0.0)) - 1
        if not np.any(valid[: surface_bin + 1]):
            raise EmptyStripError("no depth bin below the surface holds grains in every averaging block")
        top = surface_bin
        while top >= 0 and not valid[top]:
            top -= 1
        while top + 1 < n_bins and valid[top + 1]:
            top += 1
        bottom = top
        while bottom - 1 >= 0 and valid[bottom - 1]:
            bottom -= 1
        if np.any(valid[:bottom]):
            gap = centers[bottom - 1]
            msg = (
                f"the bin at z = {gap:.3g} d inside the bed holds no grains in some averaging block; "
                "use a wider strip (--strip-half-width), a wider kernel, or fewer blocks"
            )
            raise EmptyStripError(msg)
        rows = np.zeros(n_bins, dtype=bool)
        rows[bottom : top + 1] = True
        return rows, np.arange(bottom, top + 1)

    omega_ccw = np.array([r.omega_ccw for r in records])
    args = (kernel, settings, centers, edges, drum_radius, thickness, omega_nominal_ccw, mean_surface)
    sums = _accumulate(used, omega_ccw[window.start : window.stop], *args)
    rows, index = rows_of(sums.vol, sums.sampled)

    vol, sampled = sums.vol, sums.sampled
    volume_fraction, volume_fraction_err = block_ratio(vol, sampled, nb)
    velocity, velocity_err = block_ratio(sums.mom_x, vol, nb)
    velocity_z, velocity_z_err = block_ratio(sums.mom_z, vol, nb)
    mean_rel = [block_ratio(sums.rel[c], vol, nb) for c in range(3)]
    velocity_rel, velocity_rel_err = mean_rel[0]

    # Temperature: fluctuations about the mean relative velocity at each grain's own depth.
    fluct = np.zeros((n_used, n_bins))
    for k, (z, rel_x, rel_z, rel_a, grain, b, q) in enumerate(sums.cache):
        d2 = np.zeros_like(z)
        for comp, values in enumerate((rel_x, rel_z, rel_a)):
            d2 += (values - np.interp(z, centers[rows], mean_rel[comp][0][rows])) ** 2
        fluct[k] = np.bincount(b, q * d2[grain], n_bins) / 3.0
    temperature, temperature_err = block_ratio(fluct, vol, nb)

    nominal = nominal_err = None
    if sums.nom_x is not None:
        nominal, nominal_err = block_ratio(sums.nom_x, vol, nb)

    theta_series = np.array([r.surface.theta_deg for r in records])
    theta_mean, theta_err = block_mean(theta_series[window.start : window.stop], nb)
    downhill_series = np.array([r.surface.downhill_sign for r in records])
    omega_series = -downhill_series * omega_ccw
    bed_omega, bed_omega_err = block_mean(omega_series[window.start : window.stop], nb)
    offset_series = np.array([r.surface.offset for r in records])
    offset_mean, offset_err = block_mean(offset_series[window.start : window.stop], nb)
    downhill = int(np.sign(np.mean(downhill_series[window.start : window.stop])) or 1)
    omega = None if geometry.omega is None else -downhill * geometry.omega

    deep_depth = settings.deep_depth or 0.5 * (drum_radius + offset_mean)
    floor = noise_floor(centers[rows], velocity_rel[rows], velocity_rel_err[rows], deep_depth,
                        wall_rows=settings.wall_clearance)

    dt = geometry.timestep_si
    steps = np.array([r.step for r in records], dtype=np.int64)
    times_si = None if dt is None else steps * dt
    t_unit = geometry.time_unit_si
    start_step = int(steps[window.start])
    metadata = {
        "steady": window.steady,
        "steady_reason": window.steady_reason,
        "theta_deg": float(theta_mean),
        "theta_err_deg": float(theta_err),
        "frames_total": len(records),
        "frames_used": window.n_frames,
        "t_start_s": None if dt is None else float(start_step * dt),
        "t_end_s": None if dt is None else float(steps[window.stop - 1] * dt),
        "t_start": None if dt is None else float(start_step * dt / t_unit),
        "step_start": start_step,
        "step_end": int(steps[window.stop - 1]),
        "strip_half_width": float(settings.strip_half_width),
        "kernel": settings.kernel,
        "kernel_width": float(settings.kernel_width),
        "bin_spacing": float(dz),
        "bed_omega": float(bed_omega),
        "bed_omega_err": float(bed_omega_err),
        "omega": None if omega is None else float(omega),
        "bed_lag": None if not omega else float(1.0 - bed_omega / omega),
        "rotation_sense": "counter-clockwise" if downhill < 0 else "clockwise",
        "noise_floor": floor["noise_floor"],
        "noise_floor_statistical": floor["statistical"],
        "noise_floor_systematic": floor["systematic"],
        "noise_floor_depth": floor["depth"],
        "drum_radius": float(drum_radius),
        "drum_radius_source": sources.get("drum_radius"),
        "drum_thickness": float(thickness),
        "drum_thickness_source": sources.get("drum_thickness"),
        "surface_offset": float(offset_mean),
        "surface_offset_err": float(offset_err),
        "surface_reference": settings.surface_reference,
        "deep_depth": float(deep_depth),
        "wall_clearance": float(settings.wall_clearance),
        "rotation_fit": settings.rotation_fit,
        "window": {
            "method": window.method,
            "start_frame": window.start,
            "stop_frame": window.stop,
            "mser_start_kinetic_energy": window.start_kinetic_energy,
            "mser_start_theta": window.start_theta,
            "n_blocks": window.n_blocks,
            "block_frames": window.block_frames,
            "autocorrelation_frames": window.autocorrelation_frames,
        },
        "units": {
            "length": "grain diameter d",
            "velocity": "sqrt(g d)",
            "time": "sqrt(d/g)",
            "omega": "sqrt(g/d)",
            "temperature": "g d",
            "kinetic_energy": "m_d g d per grain (m_d: mass of a grain of diameter d)",
        },
        "grain_diameter_si": geometry.grain_diameter_si,
        "gravity_si": geometry.gravity_si,
        "velocity_unit_si": geometry.velocity_unit_si,
        "time_unit_si": t_unit,
        "timestep_si": dt,
        "geometry_source": geometry.source,
        "settings": {f.name: getattr(settings, f.name) for f in fields(settings)},
    }
    metadata.update(provenance or {})
    time_series = {
        "step": steps,
        "time_s": times_si,
        "time": None if times_si is None else times_si / t_unit,
        "theta_deg": theta_series,
        "kinetic_energy": np.array([r.kinetic_energy for r in records]),
        "bed_omega": omega_series,
        "surface_offset": offset_series,
        "n_deep": np.array([r.n_deep for r in records]),
    }
    return DepthProfile(
        bin_edges=edges[index[0] : index[-1] + 2],
        bin_centers=centers[rows],
        velocity=velocity[rows],
        velocity_err=velocity_err[rows],
        velocity_rel=velocity_rel[rows],
        velocity_rel_err=velocity_rel_err[rows],
        velocity_z=velocity_z[rows],
        velocity_z_err=velocity_z_err[rows],
        volume_fraction=volume_fraction[rows],
        volume_fraction_err=volume_fraction_err[rows],
        temperature=temperature[rows],
        temperature_err=temperature_err[rows],
        n_samples=sums.counts[rows],
        velocity_rel_nominal=None if nominal is None else nominal[rows],
        velocity_rel_nominal_err=None if nominal_err is None else nominal_err[rows],
        metadata=metadata,
        time_series=time_series,
    )


def coarse_grain_dumps(
    paths: Sequence[str | Path],
    geometry: DrumGeometry,
    settings: ProfileSettings | None = None,
    reader: str = "auto",
    progress: Callable[[int, int], None] | None = None,
) -> DepthProfile:
    """Read dumps and measure the profiles: :func:`~postproc.dumps.read_dumps` then :func:`coarse_grain`.

    Parameters
    ----------
    paths : sequence of path-like
        Dump files or directories.
    geometry : DrumGeometry
    settings : ProfileSettings, optional
    reader : {"auto", "mdanalysis", "pandas", "binary"}
    progress : callable, optional
        Called with (frames done, frames total).

    Returns
    -------
    DepthProfile
    """
    frames, provenance = open_dumps(paths, geometry, reader)
    total = provenance["dump_files"]
    callback = None if progress is None else (lambda k: progress(k, total))
    return coarse_grain(frames, geometry, settings, provenance=provenance, progress=callback)


def open_dumps(paths: Sequence[str | Path], geometry: DrumGeometry,
               reader: str = "auto") -> tuple[Iterator[DumpFrame], dict]:
    """The frames of a run's dumps, read lazily, and the provenance a profile's sidecar records of them.

    Every header is scanned first (:func:`~postproc.dumps.scan_dumps`), so a
    damaged dump is refused before any frame is coarse-grained.

    Returns
    -------
    frames : iterator of DumpFrame
    provenance : dict
        ``reader`` (the one resolved from ``"auto"``), ``dump_files``,
        ``dump_first``, ``dump_last`` and ``atoms``.
    """
    prefer = {"mdanalysis": "text", "pandas": "text", "binary": "binary"}.get(reader)
    files = expand_dump_paths(paths, prefer=prefer)
    headers = scan_dumps(files, geometry.dump_columns)
    kinds = {h.kind for h in headers}
    resolved = reader if reader != "auto" else ("binary" if kinds == {"binary"} else "mdanalysis")
    provenance = {
        "reader": resolved,
        "dump_files": len(files),
        "dump_first": str(headers[0].path),
        "dump_last": str(headers[-1].path),
        "atoms": headers[0].natoms,
    }
    return read_dumps(files, reader=resolved, columns=geometry.dump_columns, headers=headers), provenance
