"""The campaign layer: cases, fits, verdicts and cost, between the physics packages and the report.

- :mod:`drumflow.campaign.cases`: the case table from a workflow config;
- :mod:`drumflow.campaign.fits`: Eq. 11 per case, the shared fit, Eq. 14 and Eq. 17;
- :mod:`drumflow.campaign.verdicts`: the judgement on each of the model's claims;
- :mod:`drumflow.campaign.cost`: CPU seconds per rule;
- :mod:`drumflow.campaign.rivals`: Bonamy-Mills ranked against local mu(I) and non-local fluidity.

Nothing here imports Snakemake: the workflow's glue scripts call these
functions, and so can a notebook.
"""

from drumflow.campaign.cases import Case, apply_overrides, case_scene, expand_campaign, scene_file
from drumflow.campaign.cost import cost_table
from drumflow.campaign.errors import CampaignError
from drumflow.campaign.fits import fit_across_cases
from drumflow.campaign.verdicts import CLAIMS, judge_claims

__all__ = [
    "Case",
    "CLAIMS",
    "CampaignError",
    "apply_overrides",
    "case_scene",
    "cost_table",
    "expand_campaign",
    "fit_across_cases",
    "judge_claims",
    "scene_file",
]
