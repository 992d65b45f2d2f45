r"""Stop a run's averaging once the errors asked for are met (``phases.average.until_error``).

:class:`ErrorTarget` is the check :func:`dem_cases.runner.run_case` calls
as the run goes (``stop_check``). At a step it

1. coarse-grains every frame written up to that step with the campaign's
   settings (:func:`postproc.profiles.coarse_grain_dumps`: the steady
   window, the block errors), exactly as the workflow's profile rule will;
2. fits the model to that profile (:func:`model.fit_profile_file`), as the
   fit rule will;
3. says stop when the profile is steady and each quantity named has a
   relative standard error at most the one asked for:

   ========================  ====================================================
   ``gamma0``                the fit's ``gamma0_err / gamma0``
   ``lam``                   ``lam_err / lam``
   ``theta``                 the profile's ``theta_err_deg / theta_deg``
   ``decay_length``          the creep fit's ``decay_length_err / decay_length``
   ========================  ====================================================

The errors are the ones the report shows for the run: block averages over
the steady window, through the fit. They are errors of the time average of
this one run. The scatter between runs that differ only in their seed holds
more (``docs/tradeoff.md``: 4.5% for gamma0 at 2.6 s of averaging, against a
claimed 3.1%), and no averaging removes it, so a target far below it buys
nothing. A run stopped at its first check below the target carries a small
selection bias: the first time an estimated error dips under a line, it is
more often an underestimate. :func:`sequential_coverage` measures what that
costs on synthetic series with a known mean (``benchmarks/stopping_coverage.py``,
``docs/dem.md``).
"""

import math
import tempfile
from pathlib import Path

import numpy as np
from scipy import stats

from dem_cases.runner import StopDecision
from drumflow_base.errors import DrumflowError
from drumflow_base.run_record import SCENE_NAME, read_scene
from drumflow_base.stats import json_safe
from model import fit_profile_file
from postproc.errors import SteadyStateError
from postproc.geometry import DrumGeometry
from postproc.profiles import ProfileSettings, coarse_grain_dumps
from postproc.steady import block_mean, find_steady_window

__all__ = ["ErrorTarget", "relative_errors", "sequential_coverage"]


def relative_errors(record: dict) -> dict[str, float]:
    """The relative standard errors of one fit record (:func:`model.fit_profile_file`), NaN where there is none.

    Keys are the names ``until_error`` takes (:data:`dem_cases.spec.ERROR_TARGETS`).
    """
    fit = record.get("fit") or {}
    creep = (fit.get("regimes") or {}).get("exponential") or {}

    def ratio(err, value) -> float:
        if err is None or value is None or not math.isfinite(err) or not math.isfinite(value) or value == 0:
            return math.nan
        return abs(err / value)

    fitted = record.get("status") == "fitted"
    return {
        "gamma0": ratio(fit.get("gamma0_err"), fit.get("gamma0")) if fitted else math.nan,
        "lam": ratio(fit.get("lam_err"), fit.get("lam")) if fitted else math.nan,
        "theta": ratio(record.get("theta_err_deg"), record.get("theta_deg")),
        "decay_length": ratio(creep.get("decay_length_err"), creep.get("decay_length")) if fitted else math.nan,
    }


class ErrorTarget:
    """The check of a run's errors against its ``until_error`` (see the module docstring).

    Parameters
    ----------
    targets : dict
        Relative standard error asked for, per quantity (``gamma0``, ``lam``,
        ``theta``, ``decay_length``).
    coarse_grain : dict, optional
        :class:`~postproc.profiles.ProfileSettings` fields: the campaign's
        ``coarse_grain`` settings.
    form : {"asymptotic", "full"}
        The profile form fitted (the campaign's ``fit.form``).
    wall_margin : float
        The fit's ``wall_margin`` (d).

    Examples
    --------
    >>> check = ErrorTarget({"gamma0": 0.03}, {"strip_half_width": 3.0})
    >>> check.targets
    {'gamma0': 0.03}
    """

    def __init__(self, targets: dict, coarse_grain: dict | None = None, *, form: str = "asymptotic",
                 wall_margin: float = 1.5):
        self.targets = dict(targets)
        self.settings = ProfileSettings(**(coarse_grain or {}))
        self.form = form
        self.wall_margin = wall_margin

    @classmethod
    def for_run(cls, rundir: str | Path, coarse_grain: dict | None = None, fit: dict | None = None):
        """The check of the run in `rundir`, with the targets its ``scene.json`` asks for; None if it asks none."""
        target = read_scene(Path(rundir) / SCENE_NAME).stop_check
        if target is None:
            return None
        fit = fit or {}
        return cls(target["until_error"], coarse_grain, form=fit.get("form", "asymptotic"),
                   wall_margin=fit.get("wall_margin", 1.5))

    def __call__(self, rundir: Path, step: int) -> StopDecision:
        """Whether the run in `rundir` may stop averaging at `step` (every frame up to it is written)."""
        rundir = Path(rundir)
        scene = read_scene(rundir / SCENE_NAME)
        binary = scene.dump_format == "binary"
        pattern = scene.dump_pattern or ("dumps/drum.*.bin" if binary else "dumps/drum.*.lammpsdump")
        frames = [path for path in rundir.glob(pattern) if _step_of(path) is not None and _step_of(path) <= step]
        if not frames:
            return StopDecision(False, "no frames yet")
        try:
            profile = coarse_grain_dumps(sorted(frames, key=_step_of), DrumGeometry.from_scene(scene.path),
                                         self.settings)
            with tempfile.TemporaryDirectory(prefix="drumflow-check-") as tmp:
                path = Path(tmp) / "profiles.csv"
                profile.write(path)
                record = fit_profile_file(path, form=self.form, wall_margin=self.wall_margin)
        except DrumflowError as exc:
            return StopDecision(False, f"not yet measurable ({exc})", {"frames": len(frames)})
        meta = profile.metadata
        errors = relative_errors(record)
        summary = {"frames": len(frames), "frames_used": meta["frames_used"], "steady": bool(meta["steady"]),
                   "fit_status": record.get("status"),
                   "errors": {name: json_safe(errors[name]) for name in self.targets}}
        if not meta["steady"]:
            return StopDecision(False, f"not steady yet: {meta['steady_reason']}", summary)
        missed = [f"{name} {_percent(errors[name])} > {_percent(limit)}" for name, limit in self.targets.items()
                  if not errors[name] <= limit]  # NaN (no fit) misses
        met = ", ".join(f"{name} {_percent(errors[name])} <= {_percent(limit)}" for name, limit in self.targets.items()
                        if errors[name] <= limit)
        if missed:
            return StopDecision(False, "errors not met: " + ", ".join(missed), summary)
        return StopDecision(True, f"errors met: {met}", summary)


def _step_of(path: Path) -> int | None:
    digits = path.name.split(".")[1] if path.name.count(".") >= 2 else ""
    return int(digits) if digits.isdigit() else None


def _percent(value: float) -> str:
    return f"{100 * value:.1f}%" if math.isfinite(value) else "none"


def _ar1(rng: np.random.Generator, replicates: int, frames: int, phi: float) -> np.ndarray:
    """Stationary AR(1) series of unit variance, one per row."""
    noise = rng.standard_normal((replicates, frames)) * math.sqrt(1.0 - phi**2)
    out = np.empty((replicates, frames))
    out[:, 0] = rng.standard_normal(replicates)
    for t in range(1, frames):
        out[:, t] = phi * out[:, t - 1] + noise[:, t]
    return out


def _window_estimate(ke, theta):
    """The flow angle's mean, error and block count over the steady window, as the profiles find it; None if none."""
    try:
        window = find_steady_window(ke, theta)
    except SteadyStateError:
        return None
    mean, err = block_mean(theta[window.start:window.stop], window.n_blocks)
    return float(mean), float(err), window.n_blocks, window.steady


def sequential_coverage(rng: np.random.Generator, *, replicates: int, frames: int, checks: int, tau: float,
                        target_at: float = 0.5, mean: float = 40.0, confirm: int = 1) -> dict:
    """Coverage of the 95% interval of a run stopped at its error, against runs of a fixed length.

    Each replicate is a stationary AR(1) series of `frames` frames with
    integrated autocorrelation time `tau` (frames), unit variance and mean
    `mean`, and a kinetic-energy series like it; checked at every
    ``frames / checks`` frames, the run stops at the first check whose
    steady window is steady and whose relative block error is at most the
    target. The target is the median relative error of a run of
    ``target_at * frames`` frames (from replicates of their own), so that
    about half the runs meet it by then.

    Returns
    -------
    dict
        ``tau``, ``target_at``, ``target``, ``replicates``; the share of
        runs that stopped before the last frame (``stopped``) and their
        mean length (``mean_frames``, as a fraction of `frames`);
        ``coverage_stopped`` (the stopping rule), ``coverage_fixed_full``
        (every run to `frames`) and ``coverage_fixed_same`` (fresh runs of
        the stopped runs' lengths: the same windows without the selection);
        t intervals on the window's blocks.
    """
    phi = (tau - 1.0) / (tau + 1.0)  # tau = (1 + phi) / (1 - phi)
    every = frames // checks
    pilot_length = max(every, int(round(target_at * frames / every)) * every)
    pilot = _ar1(rng, replicates, pilot_length, phi) + mean
    pilot_ke = _ar1(rng, replicates, pilot_length, phi)
    relative = [est[1] / est[0] for est in (_window_estimate(k, t) for k, t in zip(pilot_ke, pilot, strict=True))
                if est is not None]
    target = float(np.median(relative))

    def covered(est) -> bool:
        value, err, blocks, _ = est
        return abs(value - mean) <= stats.t.ppf(0.975, blocks - 1) * err

    theta = _ar1(rng, replicates, frames, phi) + mean
    ke = _ar1(rng, replicates, frames, phi)
    fresh = _ar1(rng, replicates, frames, phi) + mean
    fresh_ke = _ar1(rng, replicates, frames, phi)
    hits = {"stopped": 0, "fixed_full": 0, "fixed_same": 0}
    lengths = []
    for k in range(replicates):
        chosen, run = None, 0
        for n in range(every, frames + 1, every):
            est = _window_estimate(ke[k, :n], theta[k, :n])
            run = run + 1 if est is not None and est[3] and est[1] / est[0] <= target else 0
            if est is not None and (n == frames or run >= confirm):
                chosen = (n, est)
                break
        n, est = chosen
        lengths.append(n)
        hits["stopped"] += covered(est)
        hits["fixed_full"] += covered(_window_estimate(ke[k], theta[k]))
        same = _window_estimate(fresh_ke[k, :n], fresh[k, :n])
        hits["fixed_same"] += covered(same)
    lengths = np.asarray(lengths)
    return {
        "tau": tau, "target_at": target_at, "target": target, "replicates": replicates,
        "stopped": float(np.mean(lengths < frames)), "mean_frames": float(lengths.mean() / frames),
        **{f"coverage_{name}": float(count / replicates) for name, count in hits.items()},
    }
