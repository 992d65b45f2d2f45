r"""Bias of the analysis choices on synthetic truth: kernel, surface reference and fit-window ends.

The judge adds, as a systematic error, half the spread of each fitted
quantity over a case's analysis variants (config ``analysis_variants``: the
same dumps coarse-grained with a Gaussian kernel, and with the surface taken
as the window's mean surface instead of each frame's own). This measures
what those choices, and the ends of the fit window, do to the fitted gamma0,
lambda, R and theta when the truth is known.

Each truth is a :class:`postproc.synthetic.SyntheticDrum` (Eq. 11's
asymptotic profile with known gamma0, lambda and R, theta, the bed's rigid
rotation and a granular temperature) written as binary dumps, with the
free surface moving from frame to frame as on the paper's drum (theta and
offset drawn per frame with the standard deviations measured over the
window of the archived case paperdomain_h75_omega0.014: 0.42 deg and
0.23 d; the profile is carried by each frame's own surface). The dumps go
through the workflow's own path: :func:`postproc.profiles.coarse_grain_dumps`
with the settings of ``config/paper_domain.yaml`` (``coarse_grain``, and each
``analysis_variants`` entry laid over it), then
:func:`model.fit_profile_file` with its ``fit`` form and wall margin and the
sidecar's noise floor, as the ``fit_profile`` rule and the judge call it.
The choices:

- ``heaviside_frame``: the configured coarse-graining (the baseline);
- every ``analysis_variants`` entry (``gaussian_kernel``, ``mean_surface``);
- ``gaussian_mean``: both changes at once (not a judge variant);
- ``top_down``, ``bottom_up``, ``bottom_down``: the baseline profile fitted
  with the top end of the fit window moved 0.5 d into the bed, or its
  bottom end (where :func:`model.select_fit_rows` stops at the noise floor)
  moved 0.5 d up or down (one row); :func:`model.fit_profile` on those
  rows. The top end cannot move up: Eq. 11 is not defined above z = 0.

Per truth, choice and quantity the table gives the mean over seeds of the
fitted value less the truth (``bias``, and ``bias_rel`` relative to the
truth), its standard error over the seeds (``bias_se``), the fit's median
statistical error (``stat_err``), the bias against it, the paired difference
from the baseline on the same dumps (much more precise than the bias
itself), and ``half_spread``: the judge's systematic, half the range of the
value over the baseline and the judge's variants, per seed, averaged over
the seeds. ``campaign_err_rel`` is the median relative statistical error of
the archived paper-drum campaign (benchmarks/results/archive/paper_domain_first),
the error a bias would be set against in a real verdict.

Usage::

    .venv/bin/python benchmarks/analysis_bias.py [--seeds 8] [--frames 40] [--output-dir benchmarks/results]
    .venv/bin/python benchmarks/analysis_bias.py --smoke --output-dir /tmp/ab   # one small truth, seconds

writes ``analysis_bias.csv`` (the table), ``analysis_bias_fits.csv`` (every
fit) and ``analysis_bias.json`` (the summary) into the output folder, and
prints the table. ``--smoke`` runs one small truth with 2 seeds; its numbers
mean nothing.

Result (2026-12-21, this 2-core machine, ``nice -n 19`` beside two DEM runs:
8 truths x 8 seeds x 7 choices, 448 fits, none failed, 125 s wall, 103 s
CPU; the committed benchmarks/results/analysis_bias*.{csv,json}, and
docs/benchmarks.md, "Analysis choices on synthetic truth"):

- No choice is unbiased within 2 standard errors for all four quantities in
  every truth. The baseline (Heaviside, per-frame surface) is the least
  biased coarse-graining for gamma0 and as good as any for lambda: gamma0 -0.2 to -1.8%
  (unbiased in 2 of 8 truths), lambda -4.0 to +2.1% (3 of 8; beyond +-1.6%
  only at H = 30 d), R -0.6 to -6.1% (0 of 8), theta -0.10 to +0.06 deg
  (7 of 8). The Gaussian kernel takes gamma0 down by 1.0-9.7% (0 of 8),
  the mean surface by 0.4-2.8% (0 of 8).
- R's residual is -0.06 to -0.18 d in every truth and follows where the
  surface is found: 0.10-0.23 d below the synthetic's top of grain centres.
  It is common to every variant, so their spread cannot see it; the
  Gaussian kernel's own smoothing pushes R up and cancels part of it (R
  unbiased in 6 of 8 truths with both variants at once, at the price of
  gamma0 -1.4 to -10.8%). Dropping the top row (``top_down``, whose bin is
  read low where the grains' volume ends at the surface) leaves gamma0
  within 0.6% of the truth and unbiased in 7 of 8 truths. Moving the bottom
  end by a row moves the fitted values by 0.3% or less, except lambda at
  H = 30 d, lambda = 3.7 d, R/lambda = 3 (+1.1%, -0.65%; baseline -4.0%):
  there the creep still runs at the wall, the noise-floor rule takes it for
  the floor (0.019 sqrt(g d)) and the window stops 5 d below the layer.
- Against the errors: the baseline's |bias| is, in the median over truths,
  1.1 (gamma0), 1.1 (lambda), 4.6 (R) and 0.3 (theta) times the fits' own
  statistical error, and at most 1.2, 2.1, 5.4 and 1.5 times the archived
  paper-drum campaign's median errors (1.5%, 1.9%, 1.1%, 0.065 deg). At the
  truth closest to the paper's drum (H = 75 d, lambda = 3.7 d, R/lambda = 3)
  it is gamma0 -0.21 +- 0.09%, lambda +0.42 +- 0.13%, R -1.08 +- 0.16%
  (-0.12 d) and theta -0.10 +- 0.03 deg.
- Half the variant spread overstates gamma0's residual in 7 of 8 truths
  (0.4-4.0% against 0.2-1.8%: it is the Gaussian kernel's own bias),
  matches lambda's within the errors in 6 of 8 (understates it in 2),
  understates R's in all 8 (0.2-2.6%, 0.02-0.08 d, against 0.6-6.1%,
  0.06-0.18 d), and is 0 for theta, which every variant shares (understated
  in 1 of 8 truths, the one above).

Assumptions that decide some of this: the synthetic profile rides on each
frame's own surface (so the mean surface can only smear it), the centres end
sharply at z = 0 over two volume-fraction plateaus (where a surface finder
puts z = 0 on a real, gradual bed is not measured here), frames are
independent, and the truth is the asymptotic Eq. 11.
"""

import csv
import json
import math
import os
import platform
import shlex
import sys
import tempfile
import time
from dataclasses import dataclass, replace
from datetime import date
from pathlib import Path

import numpy as np
import yaml

from drumflow_base.cli import ArgumentParser, run_cli
from drumflow_base.io import atomic_open, check_output_path, write_json
from drumflow_base.profile_table import read_profile_table
from model import ModelError, fit_profile, fit_profile_file, select_fit_rows
from postproc.dumps import write_binary_dump
from postproc.geometry import DrumGeometry
from postproc.profiles import ProfileSettings, coarse_grain_dumps
from postproc.synthetic import SyntheticDrum

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "config" / "paper_domain.yaml"
ARCHIVE = ROOT / "benchmarks" / "results" / "archive" / "paper_domain_first" / "campaign.json"

#: The truths bracket the campaigns: lambda 2 and 3.7 d, R/lambda 1.5 and 3, H = 30 and 75 d.
LAMBDAS = (2.0, 3.7)
R_OVER_LAMBDA = (1.5, 3.0)
RADII = (30.0, 75.0)
#: What the paper's drum measured (archive: gamma0 0.69-0.74, theta 51-57 deg, T ~ 0.18 g d in the layer).
GAMMA0 = 0.735
THETA_DEG = 52.0
THICKNESS = 2.33
BED_OMEGA = 0.0187
TEMPERATURE = 0.18
#: Per-frame surface fluctuations over the archived h75 case's window (theta_deg, surface_offset).
THETA_JITTER_DEG = 0.42
OFFSET_JITTER = 0.23
#: How far the fit-window ends move (grain diameters): one row of the 0.5 d bins.
WINDOW_SHIFT = 0.5
DUMP_EVERY = 500
FIRST_STEP = 100000

BASELINE = "heaviside_frame"
QUANTITIES = ("gamma0", "lam", "R", "theta_deg")
WINDOW_CHOICES = ("top_down", "bottom_up", "bottom_down")

TABLE_COLUMNS = (
    "truth", "H", "lam_true", "R_true", "R_over_lambda", "gamma0_true", "theta_true", "choice", "judge_variant",
    "quantity", "truth_value", "n_seeds", "n_failed", "mean", "bias", "bias_rel", "bias_se", "bias_se_rel", "pull",
    "stat_err", "stat_err_rel", "bias_over_stat", "diff_vs_baseline", "diff_se", "diff_pull", "half_spread",
    "half_spread_rel", "campaign_err_rel", "bias_over_campaign_err", "unbiased",
)
FIT_COLUMNS = ("truth", "seed", "choice", "status", "reason", "gamma0", "gamma0_err", "lam", "lam_err", "R", "R_err",
               "theta_deg", "theta_err_deg", "surface_offset", "chi2_red", "z_top", "z_bottom", "n_rows", "frames_used")


@dataclass(frozen=True)
class Truth:
    """One synthetic drum's known parameters (grain diameters, sqrt(g/d), degrees)."""

    H: float
    lam: float
    R_over_lambda: float
    gamma0: float = GAMMA0
    theta_deg: float = THETA_DEG

    @property
    def R(self) -> float:
        return self.R_over_lambda * self.lam

    @property
    def name(self) -> str:
        return f"H{self.H:g}_lam{self.lam:g}_Rl{self.R_over_lambda:g}"

    def value(self, quantity: str) -> float:
        return {"gamma0": self.gamma0, "lam": self.lam, "R": self.R, "theta_deg": self.theta_deg}[quantity]

    def drum(self) -> SyntheticDrum:
        """The synthetic drum: the layer dilated to nu = 0.45 over R, the bed at 0.55, T decaying over 0.4 lambda."""
        return SyntheticDrum(
            drum_radius=self.H, thickness=THICKNESS, theta_deg=self.theta_deg, shear_rate=self.gamma0,
            layer_thickness=self.R, creep_lambda=self.lam, nu_flow=0.45, nu_bed=0.55, nu_step_depth=self.R,
            temperature_surface=TEMPERATURE, temperature_length=0.4 * self.lam, bed_omega=BED_OMEGA,
        )


def truths(smoke: bool) -> list[Truth]:
    if smoke:
        return [Truth(H=30.0, lam=2.0, R_over_lambda=3.0)]
    return [Truth(H=H, lam=lam, R_over_lambda=ratio) for H in RADII for lam in LAMBDAS for ratio in R_OVER_LAMBDA]


# --- the synthetic run --------------------------------------------------------------------


def write_dumps(drum: SyntheticDrum, directory: Path, n_frames: int, seed: int,
                theta_jitter_deg: float, offset_jitter: float) -> Path:
    """Binary dumps of `drum` whose surface angle and offset are drawn afresh in each frame.

    The grain count of a dump may not change, so each frame keeps as many bed
    grains as the lowest surface allowed (3 standard deviations down) holds:
    the first of its independently drawn grains, an unbiased subset.
    """
    rng = np.random.default_rng(seed)
    dumps = directory / "dumps"
    dumps.mkdir(parents=True, exist_ok=True)
    lo, hi = drum.box_si()
    clip = 3.0 * offset_jitter
    n_keep = replace(drum, offset=drum.offset - clip).n_grains()
    for k in range(n_frames):
        offset = drum.offset + (float(np.clip(rng.normal(0.0, offset_jitter), -clip, clip)) if offset_jitter else 0.0)
        theta = drum.theta_deg + (float(rng.normal(0.0, theta_jitter_deg)) if theta_jitter_deg else 0.0)
        frame_drum = replace(drum, offset=offset)
        plane = frame_drum.sample_frame(rng, theta)
        n_bed = frame_drum.n_grains()
        keep = np.r_[0:n_keep, n_bed : n_bed + drum.n_saltating]
        pos, vel, rad = drum.to_lab({key: value[keep] for key, value in plane.items()})
        step = FIRST_STEP + k * DUMP_EVERY
        write_binary_dump(dumps / f"drum.{step}.bin", step, np.arange(1, keep.size + 1), pos, vel, rad, lo, hi)
    drum.write_scene(directory / "scene.json", DUMP_EVERY, "binary")
    return dumps


def _record(truth, seed, choice, status, reason=None, fit=None, theta=None, z_range=None, n_rows=None, frames=None):
    fit = fit or {}
    out = {"truth": truth.name, "seed": seed, "choice": choice, "status": status, "reason": reason}
    out.update({key: fit.get(key) for key in ("gamma0", "gamma0_err", "lam", "lam_err", "R", "R_err", "chi2_red")})
    out.update(theta or {"theta_deg": None, "theta_err_deg": None, "surface_offset": None})
    out.update(z_top=None if z_range is None else z_range[1], z_bottom=None if z_range is None else z_range[0],
               n_rows=n_rows, frames_used=frames)
    return out


def window_fits(path: Path, truth: Truth, seed: int, *, form: str, wall_margin: float, theta: dict,
                frames: int) -> list[dict]:
    """The baseline profile fitted with the ends of its fit window moved by WINDOW_SHIFT."""
    table = read_profile_table(path, ("z", "velocity_rel", "velocity_rel_err"))
    z, v, err = table["z"], table["velocity_rel"], table["velocity_rel_err"]
    floor = table.sidecar_number("noise_floor")
    rows = select_fit_rows(z, v, err, wall_margin=wall_margin, noise_floor=floor).mask
    clear = select_fit_rows(z, v, err, wall_margin=wall_margin, noise_floor=None).mask
    out = []
    if not rows.any():
        return [_record(truth, seed, c, "failed", "no rows to fit", theta=theta, frames=frames) for c in WINDOW_CHOICES]
    top, bottom = float(z[rows].max()), float(z[rows].min())
    eps = 1e-9
    masks = {
        "top_down": rows & (z <= top - WINDOW_SHIFT + eps),
        "bottom_up": rows & (z >= bottom + WINDOW_SHIFT - eps),
        "bottom_down": clear & (z >= bottom - WINDOW_SHIFT - eps) & (z <= top + eps),
    }
    for choice, mask in masks.items():
        try:
            fit = fit_profile(z[mask], v[mask], err[mask], form=form)
        except ModelError as exc:
            out.append(_record(truth, seed, choice, "failed", str(exc), theta=theta, frames=frames))
            continue
        status = "degenerate" if fit.degenerate else ("fitted" if fit.converged else "not converged")
        out.append(_record(truth, seed, choice, status, fit.reason, fit.to_dict(), theta,
                           [float(z[mask].min()), float(z[mask].max())], int(mask.sum()), frames))
    return out


def run_truth(truth: Truth, seed: int, workdir: Path, choices: dict, *, n_frames: int, form: str,
              wall_margin: float, theta_jitter_deg: float, offset_jitter: float) -> list[dict]:
    """Write one seed's dumps of `truth`, coarse-grain them with each choice and fit; the fit records."""
    directory = workdir / f"{truth.name}_seed{seed}"
    dumps = write_dumps(truth.drum(), directory, n_frames, seed, theta_jitter_deg, offset_jitter)
    geometry = DrumGeometry.from_scene(directory / "scene.json")
    records = []
    for choice, settings in choices.items():
        profile = coarse_grain_dumps([dumps], geometry, ProfileSettings(**settings))
        path = directory / f"{choice}.csv"
        profile.write(path)
        record = fit_profile_file(path, omega=BED_OMEGA, H=truth.H, form=form, wall_margin=wall_margin)
        theta = {"theta_deg": profile.theta_deg, "theta_err_deg": profile.metadata["theta_err_deg"],
                 "surface_offset": profile.metadata["surface_offset"]}
        frames = profile.metadata["frames_used"]
        records.append(_record(truth, seed, choice, record["status"], record["reason"], record["fit"], theta,
                               record["z_range"], record["rows"]["fitted"], frames))
        if choice == BASELINE:
            records += window_fits(path, truth, seed, form=form, wall_margin=wall_margin, theta=theta, frames=frames)
    for path in dumps.iterdir():
        path.unlink()
    return records


# --- the arithmetic -----------------------------------------------------------------------


def _mean_se(values) -> tuple[float, float]:
    values = np.asarray(values, dtype=float)
    if values.size == 0:
        return math.nan, math.nan
    se = float(np.std(values, ddof=1) / math.sqrt(values.size)) if values.size > 1 else math.nan
    return float(np.mean(values)), se


def _ratio(a: float, b: float) -> float:
    return a / b if b and math.isfinite(a) and math.isfinite(b) else math.nan


def measure_bias(records: list[dict], truths: list, *, baseline: str = BASELINE, judge_choices=(),
                 campaign_err_rel: dict | None = None, quantities=QUANTITIES) -> list[dict]:
    """The bias table: per truth, choice and quantity, the bias over seeds and the judge's half spread.

    Parameters
    ----------
    records : list of dict
        One per (truth name, seed, choice): ``truth``, ``seed``, ``choice``,
        ``status`` ("fitted" counts) and, per quantity q, ``q`` and its error
        (``q + "_err"``; ``theta_err_deg`` for ``theta_deg``).
    truths : list
        Objects with ``name``, ``H``, ``lam``, ``R``, ``R_over_lambda``,
        ``gamma0``, ``theta_deg`` and ``value(q)``.
    baseline : str
        The choice the differences are taken from.
    judge_choices : sequence of str
        The variants the judge spreads over (with the baseline).
    campaign_err_rel : dict, optional
        A real campaign's relative statistical error per quantity.

    Returns
    -------
    list of dict
        Rows with :data:`TABLE_COLUMNS`. ``bias`` is the mean over fitted
        seeds less the truth, ``bias_se`` the standard error of that mean,
        ``stat_err`` the median error the fits gave, ``diff_vs_baseline`` the
        mean paired difference from the baseline, ``half_spread`` the mean
        over seeds of half the range over the baseline and `judge_choices`
        (seeds where all of them fitted), and ``unbiased`` whether
        ``|bias| <= 2 bias_se``.
    """
    campaign_err_rel = campaign_err_rel or {}
    spread_set = [baseline, *[c for c in judge_choices if c != baseline]]
    by_key: dict = {}
    choices: list[str] = []
    for rec in records:
        by_key[(rec["truth"], rec["choice"], rec["seed"])] = rec
        if rec["choice"] not in choices:
            choices.append(rec["choice"])
    rows = []
    for truth in truths:
        seeds = sorted({rec["seed"] for rec in records if rec["truth"] == truth.name})

        def value(choice, seed, q, truth=truth):
            rec = by_key.get((truth.name, choice, seed))
            if rec is None or rec["status"] != "fitted" or rec.get(q) is None or not math.isfinite(rec[q]):
                return None
            return float(rec[q])

        def error(choice, seed, q, truth=truth):
            rec = by_key.get((truth.name, choice, seed))
            key = "theta_err_deg" if q == "theta_deg" else q + "_err"
            return None if rec is None or rec.get(key) is None else float(rec[key])

        for q in quantities:
            true = float(truth.value(q))
            halves = []
            for seed in seeds:
                got = [value(c, seed, q) for c in spread_set]
                if len(got) > 1 and all(g is not None for g in got):
                    halves.append(0.5 * (max(got) - min(got)))
            half, _ = _mean_se(halves)
            for choice in choices:
                vals = [value(choice, s, q) for s in seeds]
                fitted = [v for v in vals if v is not None]
                errs = [e for s, v in zip(seeds, vals) if v is not None and (e := error(choice, s, q)) is not None]
                mean, se = _mean_se(fitted)
                bias = mean - true
                pairs = [v - b for s, v in zip(seeds, vals)
                         if v is not None and (b := value(baseline, s, q)) is not None]
                diff, diff_se = _mean_se(pairs)
                stat = float(np.median(errs)) if errs else math.nan
                camp = campaign_err_rel.get(q, math.nan)
                rows.append({
                    "truth": truth.name, "H": truth.H, "lam_true": truth.lam, "R_true": truth.R,
                    "R_over_lambda": truth.R_over_lambda, "gamma0_true": truth.gamma0, "theta_true": truth.theta_deg,
                    "choice": choice, "judge_variant": choice in spread_set, "quantity": q, "truth_value": true,
                    "n_seeds": len(fitted), "n_failed": len(seeds) - len(fitted), "mean": mean, "bias": bias,
                    "bias_rel": bias / true, "bias_se": se, "bias_se_rel": se / true, "pull": _ratio(bias, se),
                    "stat_err": stat, "stat_err_rel": stat / true, "bias_over_stat": _ratio(bias, stat),
                    "diff_vs_baseline": diff, "diff_se": diff_se,
                    "diff_pull": math.nan if choice == baseline else _ratio(diff, diff_se),
                    "half_spread": half, "half_spread_rel": half / true, "campaign_err_rel": camp,
                    "bias_over_campaign_err": _ratio(bias / true, camp),
                    "unbiased": bool(math.isfinite(se) and abs(bias) <= 2.0 * se),
                })
    return rows


def summarise(rows: list[dict], *, baseline: str = BASELINE) -> dict:
    """Per choice and quantity, over the truths: how often unbiased, the largest bias against the errors;
    and per quantity whether the judge's half spread over- or under-states the baseline's bias."""
    choices = list(dict.fromkeys(r["choice"] for r in rows))
    quantities = list(dict.fromkeys(r["quantity"] for r in rows))

    def finite(values):
        return [float(v) for v in values if v is not None and math.isfinite(v)]

    per_choice = {}
    for choice in choices:
        per_choice[choice] = {}
        for q in quantities:
            sel = [r for r in rows if r["choice"] == choice and r["quantity"] == q]
            pulls = finite(abs(r["pull"]) for r in sel)
            over_stat = finite(abs(r["bias_over_stat"]) for r in sel)
            over_camp = finite(abs(r["bias_over_campaign_err"]) for r in sel)
            per_choice[choice][q] = {
                "n_truths": len(sel), "n_truths_unbiased": sum(r["unbiased"] for r in sel),
                "mean_bias_rel": float(np.mean(finite(r["bias_rel"] for r in sel))) if sel else math.nan,
                "max_abs_bias_rel": max(finite(abs(r["bias_rel"]) for r in sel), default=math.nan),
                "max_abs_pull": max(pulls, default=math.nan),
                "median_abs_bias_over_stat": float(np.median(over_stat)) if over_stat else math.nan,
                "max_abs_bias_over_stat": max(over_stat, default=math.nan),
                "max_abs_bias_over_campaign_err": max(over_camp, default=math.nan),
            }
    spread = {}
    for q in quantities:
        verdicts = {}
        for r in rows:
            if r["choice"] != baseline or r["quantity"] != q:
                continue
            bias, se, half = abs(r["bias"]), r["bias_se"], r["half_spread"]
            if not (math.isfinite(se) and math.isfinite(half)):
                verdict = "unknown"
            elif half > bias + 2.0 * se:
                verdict = "overstates"
            elif half < bias - 2.0 * se:
                verdict = "understates"
            else:
                verdict = "comparable"
            verdicts[r["truth"]] = {"abs_bias": bias, "bias_se": se, "half_spread": half, "verdict": verdict}
        spread[q] = {"by_truth": verdicts,
                     "counts": {v: sum(d["verdict"] == v for d in verdicts.values())
                                for v in ("overstates", "understates", "comparable", "unknown")}}
    unbiased = {q: [c for c in choices if per_choice[c][q]["n_truths_unbiased"] == per_choice[c][q]["n_truths"]]
                for q in quantities}
    return {"choices": per_choice, "judge_half_spread_vs_baseline_bias": spread,
            "unbiased_in_every_truth": unbiased}


def surface_offsets(records: list[dict], *, baseline: str = BASELINE) -> dict:
    """Per truth, where the baseline put the free surface: the mean over seeds of its offset and the error (d; truth 0)."""
    out = {}
    for name in dict.fromkeys(r["truth"] for r in records):
        values = [r["surface_offset"] for r in records if r["truth"] == name and r["choice"] == baseline
                  and r.get("surface_offset") is not None]
        mean, se = _mean_se(values)
        out[name] = {"mean": mean, "se": se, "n_seeds": len(values)}
    return out


def campaign_errors(path: Path = ARCHIVE) -> dict:
    """Median relative statistical errors of a judged campaign's cases (empty if it is not there)."""
    try:
        cases = json.loads(path.read_text())["cases"]
    except (OSError, ValueError, KeyError):
        return {}
    out = {}
    for q, err in (("gamma0", "gamma0_err"), ("lam", "lam_err"), ("R", "R_err"), ("theta_deg", "theta_err_deg")):
        rel = [c[err] / c[q] for c in cases if c.get(q) and c.get(err)]
        if rel:
            out[q] = float(np.median(rel))
    return out


# --- the command --------------------------------------------------------------------------


def _format(value, digits=3):
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "nan"
    return f"{value:+.{digits}f}"


def print_table(rows: list[dict], offsets: dict | None = None, file=sys.stdout) -> None:
    """One line per truth and choice: bias (% of truth) +- its error over seeds, the pull, and the judge's half spread."""
    offsets = offsets or {}
    quantities = list(dict.fromkeys(r["quantity"] for r in rows))
    head = f"{'truth':<18} {'choice':<16}" + "".join(f" {q + ' bias % (pull)':>27}" for q in quantities)
    print(head, file=file)
    print("-" * len(head), file=file)
    for truth in dict.fromkeys(r["truth"] for r in rows):
        sel = [r for r in rows if r["truth"] == truth]
        for choice in dict.fromkeys(r["choice"] for r in sel):
            cells = []
            for q in quantities:
                r = next(x for x in sel if x["choice"] == choice and x["quantity"] == q)
                cell = f"{_format(100 * r['bias_rel'], 2)} +- {100 * r['bias_se_rel']:.2f} ({_format(r['pull'], 1)})"
                cells.append(f" {cell:>27}")
            print(f"{truth:<18} {choice:<16}" + "".join(cells), file=file)
        cells = []
        for q in quantities:
            r = next(x for x in sel if x["quantity"] == q)
            cell = f"{100 * r['half_spread_rel']:.2f} (stat {100 * r['stat_err_rel']:.2f})"
            cells.append(f" {cell:>27}")
        print(f"{truth:<18} {'half spread %':<16}" + "".join(cells), file=file)
        if truth in offsets:
            found = offsets[truth]
            print(f"{truth:<18} surface found at offset {_format(found['mean'])} +- {found['se']:.3f} d (truth 0)",
                  file=file)
    print("bias: mean over seeds less the truth, % of the truth, +- its standard error; pull = bias / error;"
          " half spread: the judge's systematic (stat: the fits' median statistical error)", file=file)


def _write_csv(path: Path, rows: list[dict], columns) -> None:
    with atomic_open(path) as handle:
        writer = csv.DictWriter(handle, fieldnames=list(columns), lineterminator="\n")
        writer.writeheader()
        for row in rows:
            writer.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in row.items()})


def _json_safe(value):
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    return value


def _shown(path: Path) -> str:
    """`path` relative to the checkout when it lies inside it."""
    path = path.resolve()
    return str(path.relative_to(ROOT)) if path.is_relative_to(ROOT) else str(path)


def load_choices(config_path: Path) -> tuple[dict, list[str], str, float]:
    """The coarse-graining settings of each choice, the judge's variants, and the fit form and wall margin."""
    config = yaml.safe_load(config_path.read_text())
    base = dict(config["coarse_grain"])
    variants = config.get("analysis_variants") or {}
    choices = {BASELINE: base}
    for name, change in variants.items():
        choices[name] = {**base, **change}
    combined = {**base}
    for change in variants.values():
        combined.update(change)
    if combined not in choices.values():
        choices["gaussian_mean" if set(variants) == {"gaussian_kernel", "mean_surface"} else "all_variants"] = combined
    fit = config.get("fit") or {}
    return choices, list(variants), fit.get("form", "asymptotic"), float(fit.get("wall_margin", 1.5))


def main(argv=None):
    parser = ArgumentParser(prog="analysis_bias.py", description=__doc__.splitlines()[0])
    parser.add_argument("--smoke", action="store_true", help="one small truth, 2 seeds, 16 frames: seconds")
    parser.add_argument("--seeds", type=int, default=8, help="seeds per truth (default 8, at least 2)")
    parser.add_argument("--frames", type=int, default=40, help="dump frames per run (default 40, at least 16)")
    parser.add_argument("--theta-jitter", type=float, default=THETA_JITTER_DEG,
                        help=f"per-frame standard deviation of theta, degrees (default {THETA_JITTER_DEG})")
    parser.add_argument("--offset-jitter", type=float, default=OFFSET_JITTER,
                        help=f"per-frame standard deviation of the surface offset, d (default {OFFSET_JITTER})")
    parser.add_argument("--config", default=str(CONFIG), help="the campaign config whose choices are measured")
    parser.add_argument("--output-dir", default=str(ROOT / "benchmarks" / "results"),
                        help="folder for analysis_bias.csv, analysis_bias_fits.csv and analysis_bias.json")
    args = parser.parse_args(argv)
    if args.smoke:
        args.seeds, args.frames = 2, 16
    if args.seeds < 2:
        parser.error(f"--seeds={args.seeds}: allowed: an integer >= 2 (the bias's error needs two seeds)")
    if args.frames < 16:
        parser.error(f"--frames={args.frames}: allowed: an integer >= 16 (the steady window needs them)")
    for flag, value in (("--theta-jitter", args.theta_jitter), ("--offset-jitter", args.offset_jitter)):
        if not (math.isfinite(value) and 0.0 <= value <= 5.0):
            parser.error(f"{flag}={value}: allowed: a number from 0 to 5")
    config_path = Path(args.config)
    if not config_path.is_file():
        parser.error(f"--config={args.config}: no such file")
    out = Path(args.output_dir)
    paths = {name: out / f"analysis_bias{name}" for name in (".csv", "_fits.csv", ".json")}
    for path in paths.values():
        check_output_path(path)
    choices, judge_variants, form, wall_margin = load_choices(config_path)
    cases = truths(args.smoke)
    started, cpu0 = time.time(), time.process_time()
    records = []
    with tempfile.TemporaryDirectory(prefix="analysis_bias_") as tmp:
        for i, truth in enumerate(cases):
            for s in range(args.seeds):
                seed = 1000 * (i + 1) + s
                records += run_truth(truth, seed, Path(tmp), choices, n_frames=args.frames, form=form,
                                     wall_margin=wall_margin, theta_jitter_deg=args.theta_jitter,
                                     offset_jitter=args.offset_jitter)
            print(f"{truth.name}: {args.seeds} seeds done, {time.time() - started:.0f} s", file=sys.stderr)
    wall, cpu = time.time() - started, time.process_time() - cpu0
    campaign = campaign_errors()
    rows = measure_bias(records, cases, judge_choices=judge_variants, campaign_err_rel=campaign)
    summary = summarise(rows)
    offsets = surface_offsets(records)
    summary = {
        "command": " ".join(["benchmarks/analysis_bias.py", *map(shlex.quote, sys.argv[1:] if argv is None else argv)]),
        "date": date.today().isoformat(),
        "machine": {"node": platform.node(), "processor": platform.processor() or platform.machine(),
                    "cpus": os.cpu_count(), "load_average": list(os.getloadavg()),
                    "python": platform.python_version()},
        "wall_s": wall, "cpu_s": cpu, "smoke": args.smoke,
        "settings": {"seeds": args.seeds, "frames": args.frames, "theta_jitter_deg": args.theta_jitter,
                     "offset_jitter": args.offset_jitter, "config": _shown(config_path), "form": form,
                     "wall_margin": wall_margin, "window_shift": WINDOW_SHIFT, "choices": choices,
                     "judge_variants": judge_variants},
        "truths": [{"name": t.name, "H": t.H, "lam": t.lam, "R": t.R, "gamma0": t.gamma0, "theta_deg": t.theta_deg}
                   for t in cases],
        "campaign_err_rel": campaign,
        "failed_fits": sum(r["status"] != "fitted" for r in records),
        "surface_offset_found": offsets,
        **summary,
    }
    _write_csv(paths[".csv"], rows, TABLE_COLUMNS)
    _write_csv(paths["_fits.csv"], records, FIT_COLUMNS)
    write_json(paths[".json"], _json_safe(summary))
    print_table(rows, offsets)
    print(f"{len(records)} fits ({summary['failed_fits']} not fitted) in {wall:.0f} s wall, {cpu:.0f} s CPU;"
          f" wrote {', '.join(str(p) for p in paths.values())}")
    return 0


if __name__ == "__main__":
    sys.exit(run_cli(main))
