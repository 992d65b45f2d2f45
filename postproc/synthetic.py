r"""Synthetic drum dumps with known profiles, for validating the post-processing.

A :class:`SyntheticDrum` places grains in a half-filled drum below a flat
free surface at angle theta, with a prescribed centre-density profile (two
plateaus of volume fraction), a prescribed flow along the surface (the
linear-plus-exponential profile of Bonamy & Mills, Eq. 11) on top of a rigid
rotation of the bed at a known rate, and Gaussian velocity fluctuations of a
prescribed granular temperature. A few saltating grains fly above the
surface. An optional transient makes theta and the kinetic energy decay to
their steady values over the first frames.

Grains may overlap: the coarse-graining only sums volumes and momenta, so
the known profiles come back exactly in expectation, smoothed by the
kernel (:meth:`SyntheticDrum.expected_profile` gives the smoothed truth).

Everything is in grain diameters and sqrt(g d) except the written dumps,
which are SI like a real run's.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from postproc.dumps import DRUMFLOW_COLUMNS, write_binary_dump, write_text_dump
from postproc.geometry import DrumGeometry, FreeSurface
from postproc.kernels import Kernel


@dataclass(frozen=True)
class SyntheticDrum:
    r"""A synthetic half-filled drum with known profiles (grain diameters, sqrt(g d)).

    Parameters
    ----------
    drum_radius : float
        H.
    thickness : float
        W, along the axis.
    theta_deg : float
        Surface angle in degrees.
    offset : float
        Surface offset from the axis along e_z (0 = half full).
    shear_rate : float
        gamma0 of the linear layer (sqrt(g/d)).
    layer_thickness : float
        R, the flowing-layer thickness.
    creep_lambda : float
        lambda of Eq. 11: the creep decays as exp(2 z / lambda).
    nu_flow, nu_bed : float
        Volume fraction (of grain centres) in the flowing layer and the bed.
    nu_step_depth : float
        Depth of the step between the two plateaus.
    temperature_surface : float
        Granular temperature in the flowing layer (g d).
    temperature_length : float
        Decay length of the temperature below the layer.
    bed_omega : float
        Rigid rotation rate of the bed (sqrt(g/d)), positive.
    rotation_sense : {+1, -1}
        +1: counter-clockwise about +axis (bed rises on the +X side).
    n_saltating : int
        Grains flying 1.5-5 d above the surface.
    grain_diameter_si, gravity_si : float
        The SI units of the written dumps.
    axis, axis_point_si, gravity_direction
        The lab embedding, as in :class:`~postproc.geometry.DrumGeometry`.
    """

    drum_radius: float = 16.0
    thickness: float = 3.0
    theta_deg: float = 40.0
    offset: float = 0.0
    shear_rate: float = 0.5
    layer_thickness: float = 3.0
    creep_lambda: float = 2.0
    nu_flow: float = 0.50
    nu_bed: float = 0.60
    nu_step_depth: float = 3.0
    temperature_surface: float = 0.08
    temperature_length: float = 1.5
    bed_omega: float = 0.02
    rotation_sense: int = 1
    n_saltating: int = 5
    grain_diameter_si: float = 0.003
    gravity_si: float = 9.81
    axis: str = "z"
    axis_point_si: tuple[float, float, float] = (0.0, 0.0, 0.0)
    gravity_direction: tuple[float, float, float] = (0.0, -1.0, 0.0)
    timestep_si: float = 2e-5

    # -- the truth ----------------------------------------------------------

    def flow_velocity(self, z):
        r"""Prescribed flow along e_x relative to the bed rotation (Eq. 11 of the paper).

        :math:`v = \dot\gamma_0 (z + R + \lambda/2)` for :math:`-R \le z \le 0`,
        :math:`v = \tfrac{\lambda}{2}\dot\gamma_0 e^{2(z+R)/\lambda}` below.
        """
        z = np.asarray(z, dtype=np.float64)
        g, R, lam = self.shear_rate, self.layer_thickness, self.creep_lambda
        return np.where(z >= -R, g * (z + R + 0.5 * lam), 0.5 * lam * g * np.exp(2.0 * np.minimum(z + R, 0.0) / lam))

    def centre_volume_fraction(self, z):
        """Number density of grain centres times the grain volume: two plateaus, 0 above z = 0."""
        z = np.asarray(z, dtype=np.float64)
        return np.where(z > 0, 0.0, np.where(z >= -self.nu_step_depth, self.nu_flow, self.nu_bed))

    def temperature(self, z):
        """Prescribed granular temperature (g d)."""
        z = np.asarray(z, dtype=np.float64)
        R = self.layer_thickness
        return self.temperature_surface * np.where(z >= -R, 1.0, np.exp(np.minimum(z + R, 0.0) / self.temperature_length))

    def surface(self, theta_deg: float | None = None) -> FreeSurface:
        """The surface frame for the given angle (default: the steady one)."""
        theta = math.radians(self.theta_deg if theta_deg is None else theta_deg)
        slope = theta if self.rotation_sense > 0 else -theta
        return FreeSurface.from_angle(slope, self.offset)

    def geometry(self, with_thickness: bool = True) -> DrumGeometry:
        """The matching :class:`~postproc.geometry.DrumGeometry`."""
        tu = math.sqrt(self.grain_diameter_si / self.gravity_si)
        return DrumGeometry(
            grain_diameter_si=self.grain_diameter_si,
            axis_point_si=self.axis_point_si,
            axis=self.axis,
            gravity_direction=self.gravity_direction,
            gravity_si=self.gravity_si,
            thickness=self.thickness if with_thickness else None,
            drum_radius=self.drum_radius,
            omega=self.rotation_sense * self.bed_omega * 1.003,
            timestep_si=self.timestep_si,
            dump_columns=DRUMFLOW_COLUMNS,
            source=f"synthetic (time unit {tu:.4g} s)",
        )

    def expected_profile(self, kernel: Kernel, z, quantity: str, half_width: float = 3.0, n_points: int = 2001):
        r"""The prescribed profile as the coarse-graining should return it.

        The kernel smooths each grain's volume over depth, so a quantity
        :math:`f(z)` carried by grain centres comes back as
        :math:`\int f(z') \nu_c(z') q(z - z') dz' / \int \nu_c(z') q(z - z') dz'`
        (mass-weighted), and the volume fraction as
        :math:`\int \nu_c(z') q(z - z') dz' / V`. This evaluates those
        integrals by quadrature, independently of :mod:`postproc.profiles`.

        Parameters
        ----------
        kernel : Kernel
        z : ndarray
            Depths (grain diameters).
        quantity : {"volume_fraction", "velocity_rel", "velocity", "temperature"}
        half_width : float
            Strip half-width (for the rigid-rotation part of ``velocity``).
        """
        z = np.asarray(z, dtype=np.float64)
        reach = 0.5 + kernel.support
        zp = z[:, None] + np.linspace(-reach, reach, n_points)[None, :]
        q = kernel.volume_density(z[:, None] - zp, 0.5)
        nu_c = self.centre_volume_fraction(zp)
        # Only centres inside the drum exist: weight by the in-drum strip width.
        chord = np.sqrt(np.clip((self.drum_radius - 0.5) ** 2 - (zp + self.offset) ** 2, 0.0, None))
        width = np.minimum(half_width, chord) / half_width
        w = q * nu_c * width
        volume = math.pi / 6.0
        if quantity == "volume_fraction":
            return np.trapezoid(w, zp, axis=1) / volume
        if quantity == "velocity_rel":
            f = self.flow_velocity(zp)
        elif quantity == "velocity":
            f = self.flow_velocity(zp) + self.bed_omega * (zp + self.offset)
        elif quantity == "temperature":
            f = self.temperature(zp)
        else:
            msg = f"quantity={quantity!r} is not one of volume_fraction, velocity_rel, velocity, temperature"
            raise ValueError(msg)
        num = np.trapezoid(w * f, zp, axis=1)
        den = np.trapezoid(w, zp, axis=1)
        return np.divide(num, den, out=np.zeros_like(num), where=den > 0)

    # -- sampling ---------------------------------------------------------------

    def n_grains(self) -> int:
        """Number of grains in the bed (without the saltating ones)."""
        z = np.linspace(-(self.drum_radius + self.offset), 0.0, 20001)
        chord = 2.0 * np.sqrt(np.clip((self.drum_radius - 0.5) ** 2 - (z + self.offset) ** 2, 0.0, None))
        volume = np.trapezoid(self.centre_volume_fraction(z) * chord, z) * self.thickness
        return int(round(volume / (math.pi / 6.0)))

    def sample_frame(self, rng: np.random.Generator, theta_deg: float | None = None, speed_factor: float = 1.0):
        """One frame in the cross-section plane.

        Returns
        -------
        dict
            ``X, Y, A, VX, VY, VA, radius`` arrays (grain diameters, sqrt(g d)).
        """
        H, W = self.drum_radius, self.thickness
        r = 0.5
        n = self.n_grains()
        xs, zs = [], []
        got = 0
        z_min = -(H + self.offset)
        while got < n:
            m = 2 * (n - got) + 100
            x = rng.uniform(-H, H, m)
            z = rng.uniform(z_min, 0.0, m)
            inside = x**2 + (z + self.offset) ** 2 <= (H - r) ** 2
            accept = rng.uniform(0.0, max(self.nu_bed, self.nu_flow), m) < self.centre_volume_fraction(z)
            ok = inside & accept
            xs.append(x[ok])
            zs.append(z[ok])
            got += int(ok.sum())
        x = np.concatenate(xs)[:n]
        z = np.concatenate(zs)[:n]
        # Saltating grains above the surface, near the centre.
        ns = self.n_saltating
        x = np.concatenate([x, rng.uniform(-0.5 * H, 0.5 * H, ns)])
        z_salt = rng.uniform(1.5, 5.0, ns)
        z = np.concatenate([z, z_salt])
        a = rng.uniform(r, W - r, n + ns)
        surface = self.surface(theta_deg)
        t, nn = surface.tangent, surface.normal
        X = x * t[0] + (z + self.offset) * nn[0]
        Y = x * t[1] + (z + self.offset) * nn[1]
        omega_ccw = self.rotation_sense * self.bed_omega
        v_flow = speed_factor * self.flow_velocity(np.minimum(z, 0.0))
        v_flow[n:] = speed_factor * self.flow_velocity(0.0) * 1.2
        sigma = np.sqrt(self.temperature(np.minimum(z, 0.0)))[:, None] * speed_factor
        noise = rng.standard_normal((n + ns, 3)) * sigma
        VX = v_flow * t[0] + omega_ccw * (-Y) + noise[:, 0]
        VY = v_flow * t[1] + omega_ccw * X + noise[:, 1]
        VA = noise[:, 2]
        return {"X": X, "Y": Y, "A": a, "VX": VX, "VY": VY, "VA": VA, "radius": np.full(n + ns, r)}

    def to_lab(self, plane: dict):
        """Plane coordinates to SI lab positions and velocities."""
        geom = self.geometry()
        d = self.grain_diameter_si
        rel = np.column_stack([plane["X"], plane["Y"], plane["A"]])
        vel = np.column_stack([plane["VX"], plane["VY"], plane["VA"]])
        positions = np.asarray(self.axis_point_si) + d * rel @ geom.basis
        velocities = geom.velocity_unit_si * vel @ geom.basis
        return positions, velocities, plane["radius"] * d

    def box_si(self):
        """A fixed box holding the drum, in SI (lower and upper corners)."""
        geom = self.geometry()
        d = self.grain_diameter_si
        H = self.drum_radius + 1.0
        corners = np.array(
            [[sx * H, sy * H, sa] for sx in (-1, 1) for sy in (-1, 1) for sa in (-0.1, self.thickness + 0.1)]
        )
        lab = np.asarray(self.axis_point_si) + d * corners @ geom.basis
        return lab.min(axis=0), lab.max(axis=0)

    def write_dumps(
        self,
        directory: str | Path,
        n_frames: int,
        seed: int,
        kind: str = "text",
        transient_frames: float = 0.0,
        theta_overshoot_deg: float = 6.0,
        dump_every: int = 500,
        first_step: int = 100000,
        single_file: bool = False,
        shuffle: bool = False,
    ) -> list[Path]:
        """Write frames as LIGGGHTS-like dumps, and a matching ``scene.json``.

        Parameters
        ----------
        directory : path-like
            Run directory; dumps go to ``directory/dumps``.
        n_frames : int
        seed : int
        kind : {"text", "binary", "binary-new"}
        transient_frames : float
            Decay time (in frames) of the initial transient; 0 for none.
        theta_overshoot_deg : float
            Initial excess of theta during the transient.
        dump_every, first_step : int
            Time steps of the frames.
        single_file : bool
            All frames in one file instead of one file per frame.
        shuffle : bool
            Write atoms in random order (LAMMPS does without ``dump_modify sort``).

        Returns
        -------
        list of Path
            The dump files.
        """
        rng = np.random.default_rng(seed)
        directory = Path(directory)
        (directory / "dumps").mkdir(parents=True, exist_ok=True)
        lo, hi = self.box_si()
        paths: list[Path] = []
        suffix = ".lammpsdump" if kind == "text" else ".bin"
        for k in range(n_frames):
            decay = math.exp(-k / transient_frames) if transient_frames > 0 else 0.0
            plane = self.sample_frame(rng, self.theta_deg + theta_overshoot_deg * decay, 1.0 + 1.5 * decay)
            pos, vel, rad = self.to_lab(plane)
            ids = np.arange(1, pos.shape[0] + 1)
            if shuffle:
                order = rng.permutation(ids.size)
                ids, pos, vel, rad = ids[order], pos[order], vel[order], rad[order]
            step = first_step + k * dump_every
            path = directory / "dumps" / (f"drum{suffix}" if single_file else f"drum.{step}{suffix}")
            append = single_file and k > 0
            if kind == "text":
                write_text_dump(path, step, ids, pos, vel, rad, lo, hi, append=append)
            else:
                write_binary_dump(path, step, ids, pos, vel, rad, lo, hi, append=append, new_layout=kind == "binary-new")
            if not append:
                paths.append(path)
        self.write_scene(directory / "scene.json", dump_every, kind)
        return paths

    def write_scene(self, path: str | Path, dump_every: int = 500, kind: str = "text") -> None:
        """A drumflow-style ``scene.json`` for the synthetic drum."""
        d, g = self.grain_diameter_si, self.gravity_si
        tu = math.sqrt(d / g)
        omega = self.rotation_sense * self.bed_omega * 1.003
        scene = {
            "scene": {"name": "synthetic"},
            "derived": {
                "gravity_si": g,
                "grain_diameter_si": d,
                "time_unit_si": tu,
                "velocity_unit_si": math.sqrt(g * d),
                "drum_radius": self.drum_radius,
                "drum_radius_si": self.drum_radius * d,
                "drum_thickness": self.thickness,
                "drum_thickness_si": self.thickness * d,
                "drum_center_si": list(self.axis_point_si),
                "drum_axis": self.axis,
                "gravity_direction": list(self.gravity_direction),
                "omega": omega,
                "omega_si": omega / tu,
                "timestep_si": self.timestep_si,
                "dump_every_steps": dump_every,
                "dump_format": "text" if kind == "text" else "binary",
                "dump_columns": list(DRUMFLOW_COLUMNS),
            },
        }
        Path(path).write_text(json.dumps(scene, indent=2) + "\n")
