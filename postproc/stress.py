r"""Coarse-grained stress at the drum centre, in the free-surface frame, from the contact lists.

This module owns the stress profiles: per depth bin of the profile of
:mod:`postproc.profiles` (the same free-surface frame, strip, kernel and
bins), the stress tensor as the sum of a kinetic and a contact part, the end
walls' traction, and what follows from them: the pressure, the shear
stress, the friction coefficient mu, the inertial number I, the end walls'
share of the downhill load and the depth-wise momentum balance.

Method
------
Coordinates are the surface frame of :class:`~postproc.geometry.FreeSurface`:
x along the surface downhill, z normal to it out of the bed (z = 0 at the
surface), a along the drum axis. Stresses are positive in compression and in
units of :math:`\rho_p g d` (:math:`\rho_p` the grains' material density).
For a bin j of the strip :math:`|x| \le a`, of sampled volume per unit depth
:math:`S_j W` (the strip's width inside the drum times the gap, as for the
volume fraction):

.. math::

   s_{\alpha\beta}(z_j) = \frac{1}{S_j W}\Big[\sum_i q_{ij}\, v'_{i\alpha} v'_{i\beta}
     + \sum_{c} f_{c\alpha}\, l_{c\beta} \int_0^1 \phi\big(z_j - z_c(s)\big)\,
       \chi_c(s)\, ds\Big]

* kinetic part: :math:`q_{ij}` is grain i's volume per unit depth in bin j
  (the kernel of :mod:`postproc.kernels`; mass for a uniform density) and
  :math:`\mathbf v'` its velocity relative to the bed's rigid rotation,
  less the mean relative velocity at its own depth (the fluctuation that
  the profiles' temperature uses, so that :math:`\mathrm{tr}\,s^k = 3 \nu T`);
* contact part (Goldhirsch 2010; Weinhart, Thornton, Luding & Bokhove
  2012, as MercuryCG does it): each contact's force :math:`\mathbf f_c` on
  grain 1 times its branch vector :math:`\mathbf l_c = \mathbf x_1 - \mathbf x_2`,
  spread along the branch :math:`\mathbf x_2 + s\,\mathbf l_c`, :math:`0 \le s \le 1`:
  :math:`\phi` is the kernel's depth density (for the Heaviside bins,
  :math:`1/w` inside the bin, so the integral is the fraction of the branch
  inside the bin per unit depth) and :math:`\chi_c(s)` is 1 where the branch
  lies in the strip. The integral is done in closed form.

Time averages are ratios of sums over the frames (the numerator and
:math:`S_j W` summed separately), and every error is the scatter over
contiguous blocks of the same quantity computed from the block's sums.

From the tensor: ``pressure`` :math:`P = \mathrm{tr}\,s/3`;
``shear_stress`` :math:`\tau = -s_{xz}`, the downhill force per unit area
that the grains above a plane exert on those below (:math:`s_{xz}` holds
:math:`f_x l_z`: the x-momentum carried across planes of constant z); ``mu``
:math:`= \tau / P`; ``shear_rate`` :math:`\dot\gamma = dv_\mathrm{rel}/dz`
(the rigid rotation strains nothing); and ``inertial_number``

.. math:: I = \frac{\dot\gamma\, d}{\sqrt{P/\rho_p}} = \frac{\dot\gamma}{\sqrt{P}}
   \quad\text{(in the units here)},

with :math:`\rho_p` the grains' material density as in GDR MiDi (2004) and
Jop, Forterre & Pouliquen (2006); with the bulk density :math:`\nu\rho_p`
it would be :math:`\sqrt{\nu}` times this.

The end walls: the force of each wall contact in the strip, spread by the
kernel at the contact's depth, per unit area of wall, averaged over the two
walls: ``wall_shear_traction`` (along e_x; negative where the walls hold
the grains back), ``wall_normal_traction`` (along e_z) and
``wall_pressure`` (along the wall's normal, into the bed).

The momentum balance along e_x of the slab above depth z, per unit area of
the cross-section, in steady flow with no change along x at the centre:

.. math::

   \tau(z) = \underbrace{\int_z^{\infty} b_x\, dz'}_{\texttt{weight\_downhill}}
     + \frac{2}{W}\int_z^{\infty} t^w_x\, dz',
   \qquad b_x = \nu\, \mathbf g\cdot\mathbf e_x / g = \nu \sin\theta,

so ``wall_load_downhill`` :math:`= -\frac{2}{W}\int t^w_x` is the downhill
load the end walls carry, ``wall_share`` its fraction of the downhill
weight, and ``balance_residual`` :math:`\tau` minus the right-hand side.
The depth-wise balance assumes nothing changes along x; what the strip's
grains above z receive through the strip's two sides (the normal stress
changing along the surface) is measured from the contacts that cross them
(:func:`side_force_above`) as ``side_load_downhill``, and
``balance_residual_with_sides`` is :math:`\tau` less weight, wall and side
loads: what is left is the grains' mean acceleration.
The integrals are exact sums, per frame, per unit area :math:`2aW` of the
strip: the volume of the strip's grains above the row's depth (sphere caps
included) times :math:`\mathbf g\cdot\mathbf e_x`, and the x-force of the
wall contacts above it; so nothing above the top row is lost and no
quadrature error enters. The drum wall's contacts (a primitive wall, which
LIGGGHTS does not list) act only in the rows next to the drum wall.

Units: z in grain diameters, stresses in rho_p g d, shear rate in sqrt(g/d).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.special import ndtr

from drumflow_base.run_record import RunRecordError, read_scene
from postproc.contacts import ContactFrame, contact_layout, read_contacts
from postproc.dumps import DumpFrame
from postproc.errors import PostprocError, SettingsError
from postproc.geometry import DrumGeometry, FreeSurface, strip_sampled_width
from postproc.kernels import Kernel, make_kernel, sphere_slab_volume, spread_to_bins
from postproc.profiles import (
    DepthProfile,
    ProfileSettings,
    analyse_frame,
    coarse_grain,
    measure_drum,
    open_dumps,
)

__all__ = [
    "STRESS_COLUMNS",
    "StressError",
    "StressProfile",
    "branch_weights",
    "coarse_grain_run_stress",
    "coarse_grain_stress",
    "coarse_grain_stress_frames",
    "contact_stress",
    "friction_from_scene",
    "point_weights",
    "side_force_above",
    "write_stress_profile",
]

#: Columns that the stress appends to the profile CSV, in this order.
STRESS_COLUMNS = (
    "pressure", "pressure_err",
    "shear_stress", "shear_stress_err",
    "mu", "mu_err",
    "shear_rate", "shear_rate_err",
    "inertial_number", "inertial_number_err",
    "normal_stress", "normal_stress_err",
    "stress_xx", "stress_xx_err",
    "stress_aa", "stress_aa_err",
    "shear_stress_zx", "shear_stress_zx_err",
    "pressure_kinetic", "pressure_kinetic_err",
    "shear_stress_kinetic", "shear_stress_kinetic_err",
    "wall_shear_traction", "wall_shear_traction_err",
    "wall_normal_traction", "wall_normal_traction_err",
    "wall_pressure", "wall_pressure_err",
    "weight_downhill", "weight_downhill_err",
    "wall_load_downhill", "wall_load_downhill_err",
    "wall_share", "wall_share_err",
    "balance_residual", "balance_residual_err",
    "side_load_downhill", "side_load_downhill_err",
    "balance_residual_with_sides", "balance_residual_with_sides_err",
    "stress_resolved",
)

#: Frame axes: x downhill along the surface, z out of the bed, a along the drum axis.
_X, _Z, _A = 0, 1, 2
_GAUSS_CUTOFF = 5.0


class StressError(PostprocError):
    """The stress cannot be measured: no contact frames in the window, mismatched frames or layouts."""


# --------------------------------------------------------------------------
# Spreading a branch or a point over the depth bins


def _density(kernel: Kernel, t):
    t = np.asarray(t, dtype=np.float64)
    w = kernel.width
    if kernel.name == "heaviside":
        # At the bin's edge itself, half: the mean of the two sides of the step.
        return np.where(np.abs(t) < 0.5 * w, 1.0 / w, np.where(np.abs(t) == 0.5 * w, 0.5 / w, 0.0))
    return np.where(np.abs(t) <= _GAUSS_CUTOFF * w, np.exp(-0.5 * (t / w) ** 2) / (w * math.sqrt(2 * math.pi)), 0.0)


def _cdf(kernel: Kernel, t):
    t = np.asarray(t, dtype=np.float64)
    w = kernel.width
    if kernel.name == "heaviside":
        return np.clip(t / w + 0.5, 0.0, 1.0)
    return ndtr(t / w)


def _reach(kernel: Kernel) -> float:
    return 0.5 * kernel.width if kernel.name == "heaviside" else _GAUSS_CUTOFF * kernel.width


def branch_weights(kernel: Kernel, z1, z2, x1, x2, half_width: float, centers, spacing: float):
    r"""How much of each branch vector falls in each depth bin, per unit depth.

    For the segment from grain 2 at :math:`(x_2, z_2)` to grain 1 at
    :math:`(x_1, z_1)`, parametrised by :math:`0 \le s \le 1`, the weight at
    the bin centred at :math:`z_j` is
    :math:`\int \phi(z_j - z(s))\,\chi(s)\,ds`, with :math:`\chi = 1` where
    :math:`|x(s)| \le a`. For the Heaviside kernel of width w this is the
    fraction of the branch inside the bin and the strip, divided by w.

    Parameters
    ----------
    kernel : Kernel
        ``heaviside`` or ``gaussian`` (:func:`postproc.kernels.make_kernel`).
    z1, z2, x1, x2 : ndarray of shape (n,)
        Depths and along-surface coordinates of the two ends (grain diameters).
    half_width : float
        The strip's half-width a.
    centers : ndarray of shape (m,)
        Evenly spaced bin centres, ascending.
    spacing : float
        Their spacing.

    Returns
    -------
    contact, bin : ndarray of int
        Index into the contacts and into `centers` of each triplet.
    weight : ndarray of float
        Per unit depth (1 / grain diameters).

    Examples
    --------
    A vertical branch of length 1 across bins of width 0.5: half of it in
    each of the two bins it spans, i.e. 0.5 / 0.5 = 1 per unit depth.

    >>> k = make_kernel("heaviside", 0.5)
    >>> c, b, w = branch_weights(k, np.array([0.0]), np.array([-1.0]), np.zeros(1), np.zeros(1),
    ...                          3.0, np.array([-0.75, -0.25, 0.25]), 0.5)
    >>> b.tolist(), np.round(w, 12).tolist()
    ([0, 1], [1.0, 1.0])
    """
    z1, z2, x1, x2 = (np.asarray(v, dtype=np.float64) for v in (z1, z2, x1, x2))
    centers = np.asarray(centers, dtype=np.float64)
    n, m = z1.size, centers.size
    if n == 0 or m == 0:
        empty = np.zeros(0, dtype=np.int64)
        return empty, empty, np.zeros(0)
    dx = x1 - x2
    dz = z1 - z2
    flat = np.abs(dx) < 1e-12
    safe = np.where(flat, 1.0, dx)
    sa = np.where(flat, np.where(np.abs(x2) <= half_width, 0.0, 2.0), (-half_width - x2) / safe)
    sb = np.where(flat, np.where(np.abs(x2) <= half_width, 1.0, 2.0), (half_width - x2) / safe)
    s_lo = np.clip(np.minimum(sa, sb), 0.0, 1.0)
    s_hi = np.clip(np.maximum(sa, sb), 0.0, 1.0)
    length = s_hi - s_lo
    za = z2 + s_lo * dz
    zb = z2 + s_hi * dz
    reach = _reach(kernel)
    low = np.minimum(za, zb) - reach
    span = int(math.ceil((float(np.max(np.abs(zb - za))) + 2.0 * reach) / spacing)) + 2
    first = np.floor((low - centers[0]) / spacing).astype(np.int64)
    bins = first[:, None] + np.arange(span, dtype=np.int64)[None, :]
    zc = centers[0] + bins * spacing
    run = (zb - za)[:, None]
    steep = np.abs(run) > 1e-9
    with np.errstate(invalid="ignore", divide="ignore"):
        along = (_cdf(kernel, zc - za[:, None]) - _cdf(kernel, zc - zb[:, None])) / np.where(steep, run, 1.0)
    level = _density(kernel, zc - 0.5 * (za + zb)[:, None])
    weight = np.where(steep, along, level) * length[:, None]
    keep = (bins >= 0) & (bins < m) & (weight > 0) & (length[:, None] > 0)
    contact = np.broadcast_to(np.arange(n)[:, None], bins.shape)[keep]
    return contact, bins[keep], weight[keep]


def point_weights(kernel: Kernel, z, centers, spacing: float):
    """The kernel's depth density at each bin for points at depths `z` (the end walls' contacts).

    Returns
    -------
    point, bin : ndarray of int
    weight : ndarray of float
        Per unit depth (1 / grain diameters): a point's weights times the
        spacing add up to 1 (less what falls outside the bins).
    """
    z = np.asarray(z, dtype=np.float64)
    centers = np.asarray(centers, dtype=np.float64)
    if z.size == 0 or centers.size == 0:
        empty = np.zeros(0, dtype=np.int64)
        return empty, empty, np.zeros(0)
    reach = _reach(kernel)
    span = int(math.ceil(2.0 * reach / spacing)) + 2
    first = np.floor((z - reach - centers[0]) / spacing).astype(np.int64)
    bins = first[:, None] + np.arange(span, dtype=np.int64)[None, :]
    if kernel.name == "heaviside":
        # The bin that holds the point, exactly (a bin edge belongs to the bin above it).
        bins = np.floor((z - (centers[0] - 0.5 * spacing)) / spacing).astype(np.int64)[:, None]
        weight = np.full(bins.shape, 1.0 / spacing)
    else:
        weight = _density(kernel, centers[0] + bins * spacing - z[:, None])
    keep = (bins >= 0) & (bins < centers.size) & (weight > 0)
    point = np.broadcast_to(np.arange(z.size)[:, None], bins.shape)[keep]
    return point, bins[keep], weight[keep]


def contact_stress(kernel: Kernel, z1, z2, x1, x2, force, branch, half_width: float, centers, spacing: float):
    r"""The contact stress sums of a list of contacts, per unit depth, before dividing by the sampled volume.

    .. math:: C_{j,\alpha\beta} = \sum_c f_{c\alpha}\, l_{c\beta}\, w_{cj},

    with :math:`w_{cj}` from :func:`branch_weights`. Divided by the sampled
    volume per unit depth :math:`S_j W` this is the contact stress.

    Parameters
    ----------
    kernel : Kernel
    z1, z2, x1, x2 : ndarray of shape (n,)
        Depths and along-surface coordinates of grains 1 and 2 (grain diameters).
    force : ndarray of shape (n, 3)
        Force on grain 1 in the frame (x, z, a), in rho_p g d^3.
    branch : ndarray of shape (n, 3)
        :math:`\mathbf x_1 - \mathbf x_2` in the frame (x, z, a), grain diameters.
    half_width, centers, spacing
        As in :func:`branch_weights`.

    Returns
    -------
    ndarray of shape (n_bins, 3, 3)
        Index ``[j, alpha, beta]``: force component alpha, branch component beta.

    Examples
    --------
    One vertical contact of length 1 pushing grain 1 up with a unit force,
    inside one bin of width 1: C_zz = 1 per unit depth.

    >>> k = make_kernel("heaviside", 1.0)
    >>> c = contact_stress(k, np.array([-0.1]), np.array([-0.9]) - 0.0, np.zeros(1), np.zeros(1),
    ...                    np.array([[0.0, 1.0, 0.0]]), np.array([[0.0, 0.8, 0.0]]), 3.0, np.array([-0.5]), 1.0)
    >>> round(float(c[0, 1, 1]), 12)
    0.8
    """
    force = np.asarray(force, dtype=np.float64).reshape(-1, 3)
    branch = np.asarray(branch, dtype=np.float64).reshape(-1, 3)
    n_bins = np.asarray(centers).size
    out = np.zeros((n_bins, 3, 3))
    contact, b, w = branch_weights(kernel, z1, z2, x1, x2, half_width, centers, spacing)
    for al in range(3):
        for be in range(3):
            out[:, al, be] = np.bincount(b, w * force[contact, al] * branch[contact, be], n_bins)
    return out


def side_force_above(z1, z2, x1, x2, force_x, half_width: float, centers):
    r"""The x-force on the strip's grains above each depth from the contacts across the strip's two sides.

    A contact whose branch crosses a side :math:`x = \pm a` at a depth
    above :math:`z_j` pushes the slab :math:`\{|x| \le a, z > z_j\}` with
    its force on the end inside: :math:`+f_x` when grain 1 is inside,
    :math:`-f_x` when grain 2 is. This is the term :math:`\int \partial_x
    s_{xx}\,dz` that the depth-wise balance leaves out, measured directly.

    Returns
    -------
    ndarray of shape (n_bins,)
        In the force unit of `force_x`.
    """
    z1, z2, x1, x2, force_x = (np.asarray(v, dtype=np.float64) for v in (z1, z2, x1, x2, force_x))
    centers = np.asarray(centers, dtype=np.float64)
    in1, in2 = np.abs(x1) <= half_width, np.abs(x2) <= half_width
    cross = in1 != in2
    if not np.any(cross):
        return np.zeros(centers.size)
    xo = np.where(in1, x2, x1)[cross]
    xi = np.where(in1, x1, x2)[cross]
    zo = np.where(in1, z2, z1)[cross]
    zi = np.where(in1, z1, z2)[cross]
    side = np.sign(xo) * half_width
    s = (side - xi) / (xo - xi)
    z_cross = zi + s * (zo - zi)
    push = np.where(in1[cross], 1.0, -1.0) * force_x[cross]
    return (push[:, None] * (z_cross[:, None] > centers[None, :])).sum(axis=0)


# --------------------------------------------------------------------------
# Results


@dataclass(frozen=True)
class StressProfile:
    """Stress profiles on the rows of a :class:`~postproc.profiles.DepthProfile`.

    Attributes
    ----------
    z : ndarray of shape (n_bins,)
        The rows' depths (grain diameters), those of the depth profile.
    columns : dict of str to ndarray
        :data:`STRESS_COLUMNS` by name (stresses in rho_p g d).
    tensor, tensor_err : ndarray of shape (n_bins, 3, 3)
        The whole stress tensor :math:`s_{\\alpha\\beta}` (kinetic plus
        contact, compressive positive) in the frame (x, z, a), and its errors.
    kinetic : ndarray of shape (n_bins, 3, 3)
        Its kinetic part.
    metadata : dict
        Frames and blocks used, the density, the momentum-balance summary
        and the wall-share summary (written to the sidecar under ``stress``).
    """

    z: np.ndarray
    columns: dict = field(repr=False)
    tensor: np.ndarray = field(repr=False)
    tensor_err: np.ndarray = field(repr=False)
    kinetic: np.ndarray = field(repr=False)
    metadata: dict = field(repr=False)

    def __getitem__(self, name: str) -> np.ndarray:
        return self.columns[name]

    def to_dataframe(self) -> pd.DataFrame:
        """The stress columns, one row per bin."""
        data = {name: self.columns[name] for name in STRESS_COLUMNS}
        data["stress_resolved"] = data["stress_resolved"].astype(np.int64)
        return pd.DataFrame(data)


# --------------------------------------------------------------------------
# Block statistics


def _blocks(n_frames: int, n_blocks: int):
    return np.array_split(np.arange(n_frames), n_blocks)


def _estimate(function, sums: dict, n_blocks: int):
    """`function` of the window's sums, and its error from the scatter of `function` over the blocks' sums.

    `function` maps a dict of summed arrays to a dict of arrays; both
    results are dicts with the same keys.
    """
    value = function({k: v.sum(axis=0) for k, v in sums.items()})
    n_frames = next(iter(sums.values())).shape[0]
    per_block = [function({k: v[idx].sum(axis=0) for k, v in sums.items()}) for idx in _blocks(n_frames, n_blocks)]
    err = {key: np.stack([b[key] for b in per_block]).std(axis=0, ddof=1) / math.sqrt(n_blocks) for key in value}
    return value, err


# --------------------------------------------------------------------------
# The coarse-graining


def _frame_rotation(surface: FreeSurface) -> np.ndarray:
    """Rows: e_x, e_z, e_a in the plane coordinates (X, Y, A)."""
    t, n = surface.tangent, surface.normal
    return np.array([[t[0], t[1], 0.0], [n[0], n[1], 0.0], [0.0, 0.0, 1.0]])


def _mean_surface(surfaces: Sequence[FreeSurface]) -> FreeSurface:
    t = np.mean([s.tangent for s in surfaces], axis=0)
    offset = float(np.mean([s.offset for s in surfaces]))
    return FreeSurface.from_angle(math.atan2(t[1], t[0]), offset)


def _safe_divide(num, den):
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(den > 0, num / np.where(den > 0, den, 1.0), 0.0)


def _records(frames: Sequence[DumpFrame], geometry: DrumGeometry, settings: ProfileSettings):
    """Pass 1 of :func:`postproc.profiles.coarse_grain`, repeated: the per-frame surfaces and rotation rates."""
    plane = geometry.to_plane(frames[0])
    drum_radius, _, thickness, _ = measure_drum(plane, geometry, frames[0].header.boundary)
    if thickness is None:
        axis = "xyz".index(geometry.axis)
        thickness = (frames[0].header.box_hi_si[axis] - frames[0].header.box_lo_si[axis]) / geometry.grain_diameter_si
    records = []
    for frame in frames:
        initial = records[-1].surface if records else None
        records.append(analyse_frame(frame, geometry, settings, drum_radius, thickness, initial))
    return records, drum_radius, thickness


def coarse_grain_stress_frames(
    frames: Sequence[DumpFrame],
    pair_contacts: Sequence[ContactFrame],
    geometry: DrumGeometry,
    *,
    density_si: float,
    settings: ProfileSettings | None = None,
    wall_contacts: Sequence[ContactFrame] | None = None,
    profile: DepthProfile | None = None,
    pair_friction: float | None = None,
    wall_friction: float | None = None,
    provenance: dict | None = None,
) -> tuple[DepthProfile, StressProfile]:
    """Measure the depth profiles and the stress from frames already read.

    Parameters
    ----------
    frames : sequence of DumpFrame
        The atom frames, in time order (every frame, so that the steady
        window and the per-frame surfaces are those of the profiles).
    pair_contacts : sequence of ContactFrame
        The grain-grain contact frames (``kind="pair"``); those at the steps
        of the profile's averaging window are used.
    geometry : DrumGeometry
    density_si : float
        The grains' material density in kg/m^3 (the stress unit is rho_p g d).
    settings : ProfileSettings, optional
        The profiles' settings; the stress uses the same strip, kernel and bins.
    wall_contacts : sequence of ContactFrame, optional
        The end-wall contact frames (``kind="wall"``); without them the wall
        traction is zero and the balance has no wall term.
    profile : DepthProfile, optional
        The profile of these frames with these settings, if already computed.
    pair_friction, wall_friction : float, optional
        The sliding friction coefficients of the grain-grain and end-wall
        contacts. Given, the listed forces are limited to their Coulomb
        cone (:meth:`~postproc.contacts.ContactFrame.coulomb_limited_force_si`),
        which LIGGGHTS 3.8's lists need (``docs/stress.md``); None uses
        the forces as listed.
    provenance : dict, optional
        Where the frames came from (:func:`~postproc.profiles.open_dumps`),
        for the profile's sidecar when the profile is computed here.

    Returns
    -------
    (DepthProfile, StressProfile)

    Raises
    ------
    StressError
        If no contact frame falls in the window, or wall frames are missing
        at a step that has pair contacts.
    SettingsError
        If `density_si` is not a positive number.
    """
    settings = settings or ProfileSettings()
    if not (isinstance(density_si, (int, float)) and math.isfinite(density_si) and density_si > 0):
        raise SettingsError(f"density_si={density_si!r} must be a number > 0 (kg/m^3)")
    frames = list(frames)
    if profile is None:
        profile = coarse_grain(frames, geometry, settings, provenance=provenance)
    steps = [f.step for f in frames]
    if steps != [int(s) for s in profile.time_series["step"]]:
        raise StressError("the frames given are not those of the profile (their time steps differ)")
    window = profile.metadata["window"]
    start, stop = window["start_frame"], window["stop_frame"]
    pairs = {f.step: f for f in pair_contacts}
    walls = None if wall_contacts is None else {f.step: f for f in wall_contacts}
    used = [k for k in range(start, stop) if steps[k] in pairs]
    if not used:
        listed = sorted(pairs)
        where = f"steps {listed[0]}-{listed[-1]}" if listed else "none"
        raise StressError(f"no grain-grain contact frame inside the averaging window (steps {steps[start]}-"
                          f"{steps[stop - 1]}; contact frames: {where})")
    if walls is not None:
        lacking = [steps[k] for k in used if steps[k] not in walls]
        if lacking:
            raise StressError(f"no end-wall contact frame at step {lacking[0]}, where grain-grain contacts were dumped")
    n_used = len(used)
    n_blocks = int(min(window["n_blocks"], n_used // 2))
    if n_blocks < 2:
        raise StressError(f"{n_used} contact frame(s) in the averaging window; at least 4 are needed for block errors")
    records, drum_radius, thickness = _records(frames, geometry, settings)
    theta = np.array([r.surface.theta_deg for r in records])
    if not np.allclose(theta, profile.time_series["theta_deg"], rtol=0.0, atol=1e-9):
        raise StressError("the frames given are not those of the profile (their surface angles differ)")

    kernel = make_kernel(settings.kernel, settings.kernel_width)
    dz = settings.bin_spacing
    centers = np.asarray(profile.bin_centers, dtype=np.float64)
    n_bins = centers.size
    a = settings.strip_half_width
    d = geometry.grain_diameter_si
    force_unit = density_si * geometry.gravity_si * d**3
    gravity_plane = geometry.basis @ np.asarray(geometry.gravity_direction)
    mean_surface = (_mean_surface([records[k].surface for k in range(start, stop)])
                    if settings.surface_reference == "mean" else None)
    axis_point = np.asarray(geometry.axis_point_si)

    sums = {
        "vol": np.zeros((n_used, n_bins)),
        "sampled": np.zeros((n_used, n_bins)),
        "wall_area": np.zeros((n_used, n_bins)),
        "mom": np.zeros((n_used, n_bins, 3)),
        "kin": np.zeros((n_used, n_bins, 3, 3)),
        "con": np.zeros((n_used, n_bins, 3, 3)),
        "wall": np.zeros((n_used, n_bins, 3)),
        "wall_normal": np.zeros((n_used, n_bins)),
        "weight_above": np.zeros((n_used, n_bins)),
        "wall_above": np.zeros((n_used, n_bins)),
        "strip_area": np.zeros((n_used, n_bins)),
        "side_above": np.zeros((n_used, n_bins)),
    }
    cache = []
    n_pair = n_wall = 0
    for u, k in enumerate(used):
        rec = records[k]
        surface = mean_surface or rec.surface
        rot = _frame_rotation(surface)
        s = rec.strip
        x, z = surface.coordinates(s.X, s.Y)
        inside = np.abs(x) <= a
        z = z[inside]
        X, Y = s.X[inside], s.Y[inside]
        omega = rec.omega_ccw
        rel_plane = np.column_stack([s.VX[inside] + omega * Y, s.VY[inside] - omega * X, s.VA[inside]])
        rel = rel_plane @ rot.T
        grain, b, q = spread_to_bins(kernel, z, s.radius[inside], centers, dz)
        sums["vol"][u] = np.bincount(b, q, n_bins)
        for c in range(3):
            sums["mom"][u, :, c] = np.bincount(b, q * rel[grain, c], n_bins)
        g_frame = rot @ gravity_plane
        width = kernel.average(lambda zz, off=surface.offset: strip_sampled_width(zz, off, a, drum_radius), centers)
        sums["sampled"][u] = width * thickness
        sums["wall_area"][u] = 2.0 * width
        sums["strip_area"][u] = 2.0 * a * thickness
        # The exact volume of the strip's grains above each row's depth, times g . e_x.
        above = sphere_slab_volume(centers[None, :] - z[:, None], np.inf, s.radius[inside][:, None])
        sums["weight_above"][u] = g_frame[_X] * above.sum(axis=0)
        cache.append((z, rel, grain, b, q))

        pair = pairs[rec.step]
        n_pair += pair.n_contacts
        if pair.n_contacts:
            p1 = ((pair.position_1_si - axis_point) @ geometry.basis.T) / d
            branch = (pair.branch_si() @ geometry.basis.T) / d
            p2 = p1 - branch
            x1, z1 = surface.coordinates(p1[:, 0], p1[:, 1])
            x2, z2 = surface.coordinates(p2[:, 0], p2[:, 1])
            listed = pair.force_si if pair_friction is None else pair.coulomb_limited_force_si(pair_friction)
            f = ((listed @ geometry.basis.T) / force_unit) @ rot.T
            lf = branch @ rot.T
            sums["con"][u] = contact_stress(kernel, z1, z2, x1, x2, f, lf, a, centers, dz)
            sums["side_above"][u] = side_force_above(z1, z2, x1, x2, f[:, _X], a, centers)
        if walls is not None:
            wall = walls[rec.step]
            n_wall += wall.n_contacts
            if wall.n_contacts:
                point = ((wall.contact_point_si - axis_point) @ geometry.basis.T) / d
                xw, zw = surface.coordinates(point[:, 0], point[:, 1])
                listed = wall.force_si if wall_friction is None else wall.coulomb_limited_force_si(wall_friction)
                fw = ((listed @ geometry.basis.T) / force_unit) @ rot.T
                if "mesh" in wall.values:
                    inward = np.where(wall.values["mesh"] < 0.5, 1.0, -1.0)
                else:
                    inward = np.where(point[:, 2] < 0.5 * thickness, 1.0, -1.0)
                sel = np.abs(xw) <= a
                p_idx, b_idx, w = point_weights(kernel, zw[sel], centers, dz)
                for c in range(3):
                    sums["wall"][u, :, c] = np.bincount(b_idx, w * fw[sel][p_idx, c], n_bins)
                sums["wall_normal"][u] = np.bincount(b_idx, w * (inward[sel] * fw[sel][:, _A])[p_idx], n_bins)
                above = zw[sel][:, None] > centers[None, :]
                sums["wall_above"][u] = (fw[sel][:, _X, None] * above).sum(axis=0)

    # The fluctuations about the mean relative velocity at each grain's own depth.
    mean_rel = np.stack([_safe_divide(sums["mom"][..., c].sum(axis=0), sums["vol"].sum(axis=0)) for c in range(3)],
                        axis=1)
    for u, (z, rel, grain, b, q) in enumerate(cache):
        fluct = rel - np.column_stack([np.interp(z, centers, mean_rel[:, c]) for c in range(3)])
        for al in range(3):
            for be in range(al, 3):
                value = np.bincount(b, q * fluct[grain, al] * fluct[grain, be], n_bins)
                sums["kin"][u, :, al, be] = value
                sums["kin"][u, :, be, al] = value

    columns, tensor, tensor_err, kinetic = _columns(sums, n_blocks, centers, dz, thickness, walls is not None)
    metadata = {
        "frames_used": n_used,
        "n_blocks": n_blocks,
        "step_first": int(records[used[0]].step),
        "step_last": int(records[used[-1]].step),
        "window_frames": int(stop - start),
        "density_si": float(density_si),
        "stress_unit": "rho_p g d (rho_p: the grains' material density)",
        "sign": "compressive positive; shear_stress = -s_xz, the downhill drag of the grains above on those below",
        "inertial_number": "shear_rate d / sqrt(pressure / rho_p), rho_p the material density",
        "pressure": "trace / 3 of the kinetic plus contact stress",
        "contacts_per_frame": n_pair / n_used,
        "wall_contacts_per_frame": None if walls is None else n_wall / n_used,
        "end_walls": "measured" if walls is not None else "no wall contacts given",
        "coulomb_limit": {"pair": pair_friction, "wall": wall_friction},
        "drum_thickness": float(thickness),
        "drum_radius": float(drum_radius),
        "theta_deg": float(profile.metadata["theta_deg"]),
    }
    # The check leaves out the rows the kernel smooths across the free surface, and those next to the
    # drum wall, whose contacts LIGGGHTS does not list.
    smear = 2.0 * kernel.width if kernel.name == "gaussian" else 0.0
    metadata["momentum_balance"] = summarize_balance(centers, columns, z_top=-max(0.5, smear),
                                                     wall_margin=settings.wall_clearance + 1.0 + smear)
    metadata["wall_share"] = _share_summary(centers, columns)
    stress = StressProfile(z=centers.copy(), columns=columns, tensor=tensor, tensor_err=tensor_err, kinetic=kinetic,
                           metadata=metadata)
    return profile, stress


def _columns(sums, n_blocks, centers, dz, thickness, has_walls):
    """Every stress column and its block error from the per-frame sums."""

    def tensor_of(t):
        return (t["kin"] + t["con"]) / np.where(t["sampled"] > 0, t["sampled"], np.inf)[:, None, None]

    def quantities(t):
        s = tensor_of(t)
        kin = t["kin"] / np.where(t["sampled"] > 0, t["sampled"], np.inf)[:, None, None]
        pressure = np.trace(s, axis1=1, axis2=2) / 3.0
        shear = -s[:, _X, _Z]
        velocity = _safe_divide(t["mom"][:, _X], t["vol"])
        rate = np.gradient(velocity, centers) if centers.size > 1 else np.zeros_like(velocity)
        positive = pressure > 0
        mu = np.where(positive, shear / np.where(positive, pressure, 1.0), 0.0)
        inertial = np.where(positive, rate / np.sqrt(np.where(positive, pressure, 1.0)), 0.0)
        traction = _safe_divide(t["wall"], t["wall_area"][:, None])
        wall_pressure = _safe_divide(t["wall_normal"], t["wall_area"])
        weight = _safe_divide(t["weight_above"], t["strip_area"])
        wall_load = -_safe_divide(t["wall_above"], t["strip_area"])
        side_load = -_safe_divide(t["side_above"], t["strip_area"])
        share = _safe_divide(wall_load, weight)
        return {
            "pressure": pressure, "shear_stress": shear, "mu": mu, "shear_rate": rate, "inertial_number": inertial,
            "normal_stress": s[:, _Z, _Z], "stress_xx": s[:, _X, _X], "stress_aa": s[:, _A, _A],
            "shear_stress_zx": -s[:, _Z, _X],
            "pressure_kinetic": np.trace(kin, axis1=1, axis2=2) / 3.0, "shear_stress_kinetic": -kin[:, _X, _Z],
            "wall_shear_traction": traction[:, _X], "wall_normal_traction": traction[:, _Z],
            "wall_pressure": wall_pressure, "weight_downhill": weight, "wall_load_downhill": wall_load,
            "wall_share": share, "balance_residual": shear - (weight - wall_load),
            "side_load_downhill": side_load,
            "balance_residual_with_sides": shear - (weight - wall_load - side_load),
            "tensor": s, "kinetic": kin,
        }

    value, err = _estimate(quantities, sums, n_blocks)
    columns = {}
    for name in STRESS_COLUMNS:
        if name.endswith("_err") or name == "stress_resolved":
            continue
        columns[name] = value[name]
        columns[f"{name}_err"] = err[name]
    columns["stress_resolved"] = (value["pressure"] > 3.0 * err["pressure"]) & (value["pressure"] > 0)
    if not has_walls:
        for name in ("wall_shear_traction", "wall_normal_traction", "wall_pressure", "wall_load_downhill",
                     "wall_share"):
            columns[name] = np.zeros_like(centers)
            columns[f"{name}_err"] = np.zeros_like(centers)
    return columns, value["tensor"], err["tensor"], value["kinetic"]


def summarize_balance(z, columns, *, wall_margin: float = 1.5, z_top: float = -0.5,
                      flowing_inertial_number: float = 1e-2) -> dict:
    """How well the depth-wise momentum balance closes, over the rows of the bed.

    The rows are those below `z_top` and more than `wall_margin` above the
    deepest row (the drum wall's contacts, which are not listed, act there),
    split into the flowing rows (inertial number above
    `flowing_inertial_number`) and the rest, the creeping bed.

    Returns
    -------
    dict
        For ``all``, ``flowing`` and ``bed``: ``rows``, ``z_range``;
        ``chi2_dof``, the mean squared residual in units of its error;
        ``max_abs_pull``; ``median_relative``, the median of |residual| /
        shear_stress; ``median_relative_to_weight``, the median of
        |residual| / weight_downhill.
    """
    z = np.asarray(z, dtype=np.float64)
    rows = (z < z_top) & (z > z.min() + wall_margin + 1e-9)
    flowing = rows & (columns["inertial_number"] > flowing_inertial_number)
    out = {"flowing_inertial_number": flowing_inertial_number}
    for name, mask in (("all", rows), ("flowing", flowing), ("bed", rows & ~flowing)):
        if not np.any(mask):
            out[name] = {"rows": 0}
            continue
        residual = columns["balance_residual"][mask]
        pull = _safe_divide(residual, columns["balance_residual_err"][mask])
        full = columns["balance_residual_with_sides"][mask]
        full_pull = _safe_divide(full, columns["balance_residual_with_sides_err"][mask])
        out[name] = {
            "rows": int(np.count_nonzero(mask)),
            "z_range": [float(z[mask].min()), float(z[mask].max())],
            "chi2_dof": float(np.mean(pull**2)),
            "max_abs_pull": float(np.max(np.abs(pull))),
            "median_relative": float(np.median(_safe_divide(np.abs(residual), np.abs(columns["shear_stress"][mask])))),
            "median_relative_to_weight": float(np.median(_safe_divide(np.abs(residual),
                                                                      columns["weight_downhill"][mask]))),
            "with_sides_chi2_dof": float(np.mean(full_pull**2)),
            "with_sides_median_relative_to_weight": float(np.median(_safe_divide(np.abs(full),
                                                                                 columns["weight_downhill"][mask]))),
            "side_share_median": float(np.median(_safe_divide(columns["side_load_downhill"][mask],
                                                              columns["weight_downhill"][mask]))),
        }
    return out


def _share_summary(z, columns) -> dict:
    """The end walls' share of the downhill load at a few depths (for the sidecar)."""
    out = {}
    for depth in (1.0, 2.0, 4.0, 8.0):
        k = int(np.argmin(np.abs(z + depth)))
        if abs(z[k] + depth) <= 0.5 and columns["weight_downhill"][k] > 0:
            out[f"z=-{depth:g}"] = {"wall_share": float(columns["wall_share"][k]),
                                    "wall_share_err": float(columns["wall_share_err"][k])}
    return out


def coarse_grain_stress(
    dump_paths: Sequence[str | Path],
    contact_paths: Sequence[str | Path] | None,
    geometry: DrumGeometry,
    *,
    density_si: float,
    settings: ProfileSettings | None = None,
    reader: str = "auto",
    layout: dict | None = None,
    walls: bool = True,
    pair_friction: float | None = None,
    wall_friction: float | None = None,
) -> tuple[DepthProfile, StressProfile]:
    """Read a run's atom and contact dumps and measure its profiles and stress.

    Parameters
    ----------
    dump_paths : sequence of path-like
        Atom dump files or directories (:func:`postproc.profiles.coarse_grain_dumps`).
    contact_paths : sequence of path-like or None
        Contact dump files or directories; None: the same as `dump_paths`.
    geometry : DrumGeometry
    density_si : float
        The grains' material density (kg/m^3); a drumflow ``scene.json``
        gives it as ``derived.particle_density_si``.
    settings : ProfileSettings, optional
    reader : {"auto", "mdanalysis", "pandas", "binary"}
    layout : dict, optional
        The ``derived.contact_dumps`` block of ``scene.json`` (column names and
        which lists exist); default drumflow's layout, with wall contacts
        when `walls`.
    walls : bool
        Read the end-wall contacts (ignored when `layout` says which lists exist).
    pair_friction, wall_friction : float, optional
        See :func:`coarse_grain_stress_frames`; :func:`friction_from_scene`
        reads them from a drumflow ``scene.json``.

    Returns
    -------
    (DepthProfile, StressProfile)
    """
    frames, provenance = open_dumps(dump_paths, geometry, reader)
    frames = list(frames)
    where = list(contact_paths) if contact_paths is not None else list(dump_paths)
    pair_columns = wall_columns = None
    if layout is not None:
        pair_columns = layout.get("pair", {}).get("columns")
        walls = "wall" in layout
        wall_columns = layout.get("wall", {}).get("columns") if walls else None
    pair = read_contacts(where, "pair", pair_columns)
    wall = read_contacts(where, "wall", wall_columns) if walls else None
    return coarse_grain_stress_frames(frames, pair, geometry, density_si=density_si, settings=settings,
                                      wall_contacts=wall, pair_friction=pair_friction, wall_friction=wall_friction,
                                      provenance=provenance)


def write_stress_profile(profile: DepthProfile, stress: StressProfile, csv_path: str | Path) -> tuple[Path, Path]:
    """Write the profile CSV with the stress columns appended, and its sidecar with a ``stress`` block.

    The leading columns are the profile's own (``PROFILE_COLUMNS`` first);
    :data:`STRESS_COLUMNS` follow. Both files are written atomically, the
    sidecar first and removed again if the CSV fails.

    Returns
    -------
    (Path, Path)
        The CSV and JSON paths.
    """
    import json

    from drumflow_base.profile_table import write_profile_table
    from drumflow_base.stats import json_safe

    csv_path = Path(csv_path)
    if csv_path.suffix == ".json":
        raise SettingsError(f"{csv_path}: the output must not end in .json")
    if not np.array_equal(np.asarray(profile.bin_centers), stress.z):
        raise StressError("the stress rows are not the profile's")
    table = pd.concat([profile.to_dataframe(), stress.to_dataframe()], axis=1)
    text = table.to_csv(index=False, float_format="%.10g", lineterminator="\n")
    sidecar = profile.sidecar()
    sidecar["stress"] = stress.metadata
    body = json.dumps(json_safe(sidecar, nan_to_none=False), indent=2, allow_nan=False) + "\n"
    return write_profile_table(csv_path, text, body)


def density_from_scene(scene_json: str | Path) -> float:
    """The grains' material density (kg/m^3) from a drumflow ``scene.json`` (or its run folder).

    Raises
    ------
    StressError
        If the file cannot be read or has no ``derived.particle_density_si``.
    """
    try:
        return read_scene(scene_json, require=("particle_density_si",)).particle_density_si
    except RunRecordError as exc:
        raise StressError(str(exc)) from None


def friction_from_scene(scene_json: str | Path) -> tuple[float, float | None]:
    """The grain-grain and grain-end-wall friction coefficients of a drumflow ``scene.json``.

    The end-wall coefficient is None where the scene gives none (periodic or frictionless end walls).

    Raises
    ------
    StressError
        If the file cannot be read or has no ``scene.friction.particle_particle``.
    """
    try:
        record = read_scene(scene_json, require=("pair_friction",))
    except RunRecordError as exc:
        raise StressError(str(exc)) from None
    return record.pair_friction, record.wall_friction


def layout_from_scene(scene_json: str | Path) -> dict:
    """The contact lists of a drumflow run (``derived.contact_dumps``).

    Raises
    ------
    StressError
        If the scene was rendered without ``output.contacts``.
    """
    layout = contact_layout(scene_json)
    if layout is None:
        raise StressError(f"{scene_json}: the run dumped no contacts; render it with output.contacts: true")
    return layout


def coarse_grain_run_stress(scene_json: str | Path, dumps: str | Path, settings: ProfileSettings | None = None,
                            reader: str = "auto") -> tuple[DepthProfile, StressProfile]:
    """:func:`coarse_grain_stress` of a drumflow run: geometry, density, friction and contact lists from its ``scene.json``.

    What the workflow's ``coarse_grain_stress`` rule and ``python -m postproc stress`` both run.

    Raises
    ------
    StressError
        If the scene was rendered without ``output.contacts`` or lacks the density or friction.
    """
    pair_friction, wall_friction = friction_from_scene(scene_json)
    return coarse_grain_stress([dumps], None, DrumGeometry.from_scene(scene_json),
                               density_si=density_from_scene(scene_json), settings=settings, reader=reader,
                               layout=layout_from_scene(scene_json), pair_friction=pair_friction,
                               wall_friction=wall_friction)
