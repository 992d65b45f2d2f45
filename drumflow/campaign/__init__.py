"""The campaign layer: cases, fits, verdicts and cost, between the physics packages and the report.

- :mod:`drumflow.campaign.cases`: the case table from a workflow config;
- :mod:`drumflow.campaign.fits`: Eq. 11 per case, the shared fit, Eq. 14 and Eq. 17;
- :mod:`drumflow.campaign.verdicts`: the judgement on each of the model's claims;
- :mod:`drumflow.campaign.cost`: CPU seconds per rule;
- :mod:`drumflow.campaign.rivals`: Bonamy-Mills ranked against local mu(I) and non-local fluidity.

Nothing here imports Snakemake: the workflow's glue scripts call these
functions, and so can a notebook.
"""

import importlib

_EXPORTS = {
    "Case": "cases",
    "CLAIMS": "verdicts",
    "CampaignError": "errors",
    "apply_overrides": "cases",
    "case_scene": "cases",
    "cost_table": "cost",
    "expand_campaign": "cases",
    "fit_across_cases": "fits",
    "judge_claims": "verdicts",
    "scene_file": "cases",
}
"""Each name and the submodule it comes from: imported on first use (PEP 562), so that the Snakefile,
which needs only the case table, does not import scipy.stats and pandas at every parse."""

__all__ = ["CLAIMS", "Case", "CampaignError", "apply_overrides", "case_scene", "cost_table", "expand_campaign",
           "fit_across_cases", "judge_claims", "scene_file"]


def __getattr__(name: str):
    if name in _EXPORTS:
        return getattr(importlib.import_module(f"drumflow.campaign.{_EXPORTS[name]}"), name)
    raise AttributeError(f"module 'drumflow.campaign' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_EXPORTS))
