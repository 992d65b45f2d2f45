r"""Synthetic campaigns with a known truth, to show that each verdict can hold, fail or stay inconclusive.

:func:`write_synthetic_campaign` writes, for each case, a profile CSV and
sidecar as postproc would (velocity from the model with Gaussian noise of a
stated relative error and floor, volume fraction from Eq. 10, a granular
temperature, theta from Eq. 14 with its error) and the case table that
``python -m drumflow judge`` reads. A :class:`Truth` says how the campaign
departs from the model: gamma0 rising with Omega, theta curved in Omega,
R scaling with another power of Omega, the full form of the profile instead
of Eq. 11, a temperature that falls through the layer.

Units are the packages': lengths in d, rates in sqrt(g/d), velocities in sqrt(g d).
"""

import json
import math
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from drumflow.campaign import judge
from drumflow.campaign.judge import write_case_table
from drumflow_base.io import atomic_open
from drumflow_base.profile_table import PROFILE_COLUMNS
from model import velocity_profile
from model.equations import finite_lambda_thickness

__all__ = ["COVERAGE_MEASURES", "COVERAGE_TRUTH", "Truth", "interval_coverage", "write_synthetic_campaign"]


@dataclass(frozen=True)
class Truth:
    """What the synthetic DEM does: the model's parameters and how the campaign departs from the model.

    Attributes
    ----------
    gamma0, lam : float
        The layer's shear rate (sqrt(g/d)) and the screening length (d).
    phi_M_deg, p : float
        Eq. 14's angle of repose (deg) and slope.
    form : {"asymptotic", "full"}
        The profile form the velocity follows.
    gamma0_rise : float
        Relative rise of gamma0 from the lowest to the highest Omega of the
        campaign (0: independent, as the model says).
    theta_alpha : float
        theta = Phi_M + p' Omega^alpha, p' chosen to give the same theta at
        Omega = 0.02 (1: Eq. 14).
    R_omega_exponent : float
        R = H (4 Omega0 / (3 gamma0))^(1/2) (Omega / Omega0)^e with Omega0 = 0.02
        (1/2: Eq. 17).
    temperature_log_span : float
        ln(T_top / T_bottom) across the layer (0: constant).
    R_order : {"finite", "leading"}
        R from the model's flux condition at finite lambda, R^2 + lambda R +
        lambda^2/2 = R_17^2 (the model's truth), or Eq. 17's leading order R = R_17.
    layer_shear_fall : float
        Relative fall of the shear rate from -R up to the surface (0: a linear layer;
        0.5: it falls by half).
    creep_form : {"exponential", "gaussian"}
        The creep below -R: Eq. 11's exponential of decay length lambda/2, or a
        Gaussian exp(-((z + R)/w)^2) with w = 3 lambda / sqrt(6), as deep at -R - 3 lambda.
    bed_packing : float
        The bed's plateau of the volume fraction (0.64, nu_c*; 0.519 for two
        close-packed monolayers in a 2.33 d gap); the layer's is nu_l*/nu_c* of it.
    seed_scatter : float
        Relative standard deviation of gamma0 between cases (a seed component
        of the noise, drawn once per case; 0: none).
    relative_error, floor : float
        Error of v: relative_error * v + floor (sqrt(g d)), and the noise drawn from it; the
        volume fraction's error is max(0.002, relative_error / 5), the temperature's relative
        error max(0.01, 2 relative_error).
    theta_err_deg : float or None
        The flow angle's error (deg); None writes no error.
    """

    gamma0: float = 0.55
    lam: float = 1.6
    phi_M_deg: float = 34.0
    p: float = 7.0
    form: str = "asymptotic"
    gamma0_rise: float = 0.0
    theta_alpha: float = 1.0
    R_omega_exponent: float = 0.5
    temperature_log_span: float = 0.0
    R_order: str = "finite"
    layer_shear_fall: float = 0.0
    creep_form: str = "exponential"
    bed_packing: float = 0.64
    seed_scatter: float = 0.0
    relative_error: float = 0.02
    floor: float = 2e-4
    theta_err_deg: float | None = 0.2


def _case_values(truth: Truth, omega: float, H: float, omegas) -> dict:
    lo, hi = min(omegas), max(omegas)
    rise = 0.0 if hi == lo else truth.gamma0_rise * (omega - lo) / (hi - lo)
    gamma0 = truth.gamma0 * (1.0 + rise)
    omega0 = 0.02
    R = H * math.sqrt(4.0 * omega0 / (3.0 * truth.gamma0)) * (omega / omega0) ** truth.R_omega_exponent
    if truth.R_order == "finite":
        R = finite_lambda_thickness(R, truth.lam)
    p_eff = truth.p * omega0 ** (1.0 - truth.theta_alpha)
    theta = truth.phi_M_deg + math.degrees(p_eff * omega**truth.theta_alpha)
    return {"gamma0": gamma0, "R": R, "theta_deg": theta}


def _velocity(z, truth: Truth, gamma0: float, R: float):
    """The synthetic profile: the model's, or one departing from it in the layer or the creep."""
    v = velocity_profile(z, gamma0=gamma0, lam=truth.lam, R=R, form=truth.form)
    lam = truth.lam
    if truth.layer_shear_fall:
        s = np.clip(z + R, 0.0, None)
        layer = gamma0 * (0.5 * lam + s - truth.layer_shear_fall * s**2 / (2.0 * R))
        v = np.where(z >= -R, layer, v)
    if truth.creep_form == "gaussian":
        w = 3.0 * lam / math.sqrt(6.0)
        v = np.where(z < -R, 0.5 * gamma0 * lam * np.exp(-(((z + R) / w) ** 2)), v)
    return v


def write_synthetic_campaign(folder, cases, truth: Truth = Truth(), seed: int = 0) -> Path:
    """Write a synthetic campaign into `folder` and return its case table's path.

    Parameters
    ----------
    folder : path-like
    cases : sequence of dict
        Each with ``omega`` and ``H``, optional ``restitution`` (default 0.6)
        and ``theta_err`` (False to write no theta error for that case).
    truth : Truth
    seed : int
        Seed of the noise; the same seed gives the same files.
    """
    folder = Path(folder)
    rng = np.random.default_rng(seed)
    omegas = [c["omega"] for c in cases]
    rows = []
    for index, case in enumerate(cases):
        omega, H = float(case["omega"]), float(case["H"])
        values = _case_values(truth, omega, H, omegas)
        z = np.arange(-H + 0.25, 0.75, 0.5)
        zc = np.minimum(z, 0.0)
        if truth.seed_scatter:
            values["gamma0"] *= 1.0 + truth.seed_scatter * float(rng.standard_normal())
        v = _velocity(zc, truth, values["gamma0"], values["R"])
        v = np.where(z > 0.0, v[z <= 0.0].max() if np.any(z <= 0.0) else 0.0, v)
        err = truth.relative_error * np.abs(v) + truth.floor
        v_noisy = v + err * rng.standard_normal(z.size)
        R, lam = values["R"], truth.lam
        bed, layer = truth.bed_packing, truth.bed_packing * 0.55 / 0.64
        nu = np.where(zc >= -R, layer, bed - (bed - layer) * np.exp((zc + R) / lam))
        nu_err = np.full(z.size, max(0.002, 0.2 * truth.relative_error))
        nu_noisy = nu + nu_err * rng.standard_normal(z.size)
        T = 1e-3 * np.exp(truth.temperature_log_span * np.clip(zc + R, 0.0, None) / R)
        T = np.where(zc < -R, 1e-3 * np.exp((zc + R) / lam), T)
        t_rel = max(0.01, 2.0 * truth.relative_error)
        T_err = t_rel * T
        T_noisy = T * (1.0 + t_rel * rng.standard_normal(z.size))
        name = f"case{index:02d}_omega{omega:g}_H{H:g}"
        sub = folder / name
        sub.mkdir(parents=True, exist_ok=True)
        table = {"z": z, "velocity": v_noisy, "velocity_err": err, "volume_fraction": nu_noisy,
                 "volume_fraction_err": nu_err, "temperature": T_noisy, "n_samples": np.full(z.size, 500.0),
                 "velocity_rel": v_noisy, "velocity_rel_err": err, "temperature_err": T_err}
        columns = [*PROFILE_COLUMNS, "temperature_err"]
        with atomic_open(sub / "profiles.csv") as handle:
            handle.write(",".join(columns) + "\n")
            for i in range(z.size):
                handle.write(",".join(repr(float(table[c][i])) for c in columns) + "\n")
        theta_err = truth.theta_err_deg if case.get("theta_err", True) else None
        theta = values["theta_deg"] + (theta_err or 0.0) * float(rng.standard_normal())
        sidecar = {"omega": omega, "drum_radius": H, "drum_thickness": case.get("W", 2.33), "theta_deg": theta, "theta_err_deg": theta_err,
                   "noise_floor": truth.floor, "steady": True, "steady_reason": None, "truth": values}
        (sub / "profiles.json").write_text(json.dumps(sidecar))
        rows.append({"case": name, "profiles": f"{name}/profiles.csv", "omega": omega, "H": H,
                     "restitution": case.get("restitution", 0.6), "series": f"H{H:g}_e{case.get('restitution', 0.6):g}",
                     "family": "synthetic"})
    path = folder / "cases.csv"
    write_case_table(path, rows)
    return path


COVERAGE_MEASURES = {"layer_curvature": 0.0, "creep_curvature": 0.0, "creep_stretch": 1.0, "creep_length_ratio": 1.0,
                     "creep_over_layer_lambda": 1.0, "layer_slope": None}
"""The per-case measures whose intervals :func:`interval_coverage` checks, with their truth (None: gamma0)."""

COVERAGE_TRUTH = Truth(gamma0=0.63, lam=2.8)
"""The paper's drum inside the model's domain, where every measure of :data:`COVERAGE_MEASURES` is made."""


def interval_coverage(n: int, truth: Truth = COVERAGE_TRUTH, seed0: int = 0,
                      case: dict | None = None) -> pd.DataFrame:
    """How often the per-case 95% intervals of the judge cover the truth, over `n` model-true synthetic cases.

    One row per measure of :data:`COVERAGE_MEASURES` (truth: 0 for the curvatures, 1 for beta and the
    creep lengths, the true gamma0 for the layer slope): cases measured, the fraction covered at 68%
    and 95%, and the median 95% half-width. `case` defaults to the paper's drum at Omega = 0.014
    (R/lambda about 4).
    """
    case = case or {"omega": 0.014, "H": 75.0}
    hits = {name: [] for name in COVERAGE_MEASURES}
    for i in range(n):
        with tempfile.TemporaryDirectory(prefix="drumflow-coverage-") as tmp:
            path = write_synthetic_campaign(Path(tmp), [case], truth, seed=seed0 + i)
            prepared = judge.prepare_case(judge.read_case_table(path)[0], wall_margin=1.5, settings=judge.Settings())
        for name, target in COVERAGE_MEASURES.items():
            item = prepared["shapes"].get(name)
            if item is None:
                continue
            target = truth.gamma0 if target is None else target
            err = float(np.hypot(item["stat_err"], item["sys_err"]))
            hits[name].append((abs(item["value"] - target) / err if err > 0 else np.inf, 1.96 * err))
    rows = []
    for name, values in hits.items():
        pulls = np.array([p for p, _ in values])
        rows.append({"measure": name, "cases": len(values), "covered_68": float(np.mean(pulls <= 1.0)),
                     "covered_95": float(np.mean(pulls <= 1.96)),
                     "median_half_width_95": float(np.median([w for _, w in values]))})
    return pd.DataFrame(rows)
