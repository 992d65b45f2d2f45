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
more often an underestimate. Checks spaced a tenth of the maximum apart and
the steady window's block count keep that small; ``docs/dem.md`` gives the
coverage measured.
"""

import json
import math
import tempfile
from pathlib import Path

from dem_cases.runner import StopDecision
from drumflow_base.errors import DrumflowError
from model import fit_profile_file
from postproc.geometry import DrumGeometry
from postproc.profiles import ProfileSettings, coarse_grain_dumps

__all__ = ["ErrorTarget", "relative_errors"]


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
        data = json.loads((Path(rundir) / "scene.json").read_text())
        target = data["derived"].get("stop_check")
        if target is None:
            return None
        fit = fit or {}
        return cls(target["until_error"], coarse_grain, form=fit.get("form", "asymptotic"),
                   wall_margin=fit.get("wall_margin", 1.5))

    def __call__(self, rundir: Path, step: int) -> StopDecision:
        """Whether the run in `rundir` may stop averaging at `step` (every frame up to it is written)."""
        rundir = Path(rundir)
        scene_json = rundir / "scene.json"
        derived = json.loads(scene_json.read_text())["derived"]
        binary = derived.get("dump_format") == "binary"
        pattern = derived.get("dump_pattern") or ("dumps/drum.*.bin" if binary else "dumps/drum.*.lammpsdump")
        frames = [path for path in rundir.glob(pattern) if _step_of(path) is not None and _step_of(path) <= step]
        if not frames:
            return StopDecision(False, "no frames yet")
        try:
            profile = coarse_grain_dumps(sorted(frames, key=_step_of), DrumGeometry.from_scene(scene_json),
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
                   "errors": {name: _json(errors[name]) for name in self.targets}}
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


def _json(value: float) -> float | None:
    return value if math.isfinite(value) else None
