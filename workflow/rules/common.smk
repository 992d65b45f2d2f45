# The campaign's case table, from the validated config, and the helpers the
# rules share. A bad config stops here, before any job, with the field named:
# first the JSON schema (config/schemas/config.schema.yaml, with its defaults
# filled in), then every case's scene (dem_cases.spec), by the library's own
# check (drumflow.campaign.cases.check_campaign_config).
import math
import os
import re

from snakemake.exceptions import WorkflowError

from dem_cases.fills import group_by_fill
from dem_cases.schedule import plan_schedule
from drumflow.campaign.cases import check_campaign_config
from drumflow.campaign.cases import scene_family
from drumflow_base.errors import DrumflowError

try:
    CHECKED = check_campaign_config(config)
except DrumflowError as exc:
    raise WorkflowError(f"invalid campaign config: {exc}") from None
config.update(CHECKED["config"])
CASES = CHECKED["cases"]

CAMPAIGN = config["campaign"]["name"]
VARIANTS = sorted(config.get("analysis_variants", {}))

LANDING = f"results/plot_campaign/{CAMPAIGN}/landing.html"
"""The report's front-page verdict table (rule plot_campaign); workflow.rst includes it only once it exists."""
config["report_landing"] = LANDING if os.path.exists(LANDING) else ""

CASE_PARENT = {
    name: case.branch_from for name, case in CASES.items() if case.branch_from
}
"""Branched cases (a group's branch_from) to the finished case whose flowing bed they start from (dem_cases.branches)."""

FILLS = (
    group_by_fill(
        {name: case.scene for name, case in CASES.items() if name not in CASE_PARENT}
    )
    if config["dem"]["share_fills"]
    else {}
)
"""The shared fills (dem.share_fills): each named after its first case, to the cases that branch from it.

Cases whose scenes share a fill key (dem_cases.fills.fill_key: the same
grains, drum and fill, at any Omega, transient or averaging) fill once; a
case alone with its key fills the drum in its own run, as without sharing.
"""
CASE_FILL = {case: fill for fill, cases in FILLS.items() for case in cases}


wildcard_constraints:
    case="|".join(re.escape(name) for name in CASES),
    fill="|".join(re.escape(name) for name in FILLS) or "no-fill",
    campaign=re.escape(CAMPAIGN),
    variant="|".join(re.escape(name) for name in VARIANTS) or "no-variant",


CONTACT_CASES = sorted(
    name for name, case in CASES.items() if case.scene.writes_contacts
)
"""The cases whose runs dump their contact lists."""


def judged_profile(case, part="profiles"):
    """The profile CSV (or, part="sidecar", its JSON) the judge reads for a case: with the stress where there is one.

    The stress profile's leading columns and sidecar are the profile's own
    (postproc.stress), so the judge fits the same numbers and can also
    rank the rivals (creep_needs_nonlocal).
    """
    step = (
        rules.coarse_grain_stress
        if case in CONTACT_CASES
        else rules.coarse_grain_profiles
    )
    return expand(getattr(step.output, part), case=case)[0]


def case_scene_file(wildcards):
    """The scene YAML a case starts from."""
    return str(CASES[wildcards.case].scene_path)


def case_overrides(wildcards):
    """The scene fields a case sets, as dotted names."""
    return CASES[wildcards.case].overrides


def case_omega(wildcards):
    """The case's nominal rotation rate, in sqrt(g/d)."""
    return CASES[wildcards.case].omega


def variant_settings(wildcards):
    """The coarse-graining settings of one analysis variant: the config's, with the variant's changes."""
    return {**config["coarse_grain"], **config["analysis_variants"][wildcards.variant]}


def case_table():
    """Per case, in name order, what the judge needs besides its profile (drumflow.campaign.judge).

    Its Omega and H, restitution, rotation-rate series (Eq. 14 is fitted per
    series), family (cases that share grains and walls, which the
    independence claims and Eq. 17 compare) and the share of its own steps
    spent averaging (a case branched from a shared fill did not run the
    fill's steps), kept in the case table as a record: the judge prices what
    would decide an inconclusive verdict in new seeds, from the CPU seconds.
    """
    rows = []
    for name in sorted(CASES):
        case = CASES[name]
        schedule = plan_schedule(case.scene)
        rows.append(
            {
                "case": name,
                "omega": case.omega,
                "H": case.radius,
                "restitution": case.scene.grains.restitution,
                "series": case.series,
                "family": scene_family(case.scene.to_dict()),
                "average_fraction": schedule.averaging_share(
                    branched=name in CASE_FILL or name in CASE_PARENT
                ),
            }
        )
    return rows


def liggghts_ranks(wildcards):
    """MPI ranks of a case's LIGGGHTS run: one per `dem.grains_per_rank` grains.

    Measured here (benchmarks/dem_throughput.py): 2 ranks run the 1414-grain
    default drum 1.34 times as fast as 1, and a 5720-grain drum 1.88 times, so
    a small drum leaves its second core to another case.
    """
    count = plan_schedule(CASES[wildcards.case].scene).insertion.particle_count
    return max(1, math.ceil(count / config["dem"]["grains_per_rank"]))


def case_fill(wildcards):
    """The fill.json of the shared fill a case branches from; none for a case that fills the drum itself."""
    fill = CASE_FILL.get(wildcards.case)
    return [] if fill is None else expand(rules.fill_drum.output.fill, fill=fill)[0]


def case_parent(wildcards):
    """The diagnostics.json of the case a branched case starts from; none for a case that turns its own fill."""
    parent = CASE_PARENT.get(wildcards.case)
    return (
        []
        if parent is None
        else expand(rules.run_liggghts.output.diagnostics, case=parent)[0]
    )


def fill_scene(wildcards):
    """The rendered case a shared fill runs: its first case's scene.json (any case of the group would do)."""
    return expand(rules.render_deck.output.scene, case=FILLS[wildcards.fill][0])[0]


def fill_ranks(wildcards):
    """MPI ranks of a shared fill: those of its cases (liggghts_ranks)."""
    scene = CASES[FILLS[wildcards.fill][0]].scene
    count = plan_schedule(scene).insertion.particle_count
    return max(1, math.ceil(count / config["dem"]["grains_per_rank"]))


def fill_minutes(wildcards, threads):
    """Wall minutes a cluster job of a shared fill asks for: twice the estimate from its particle-steps."""
    schedule = plan_schedule(CASES[FILLS[wildcards.fill][0]].scene)
    particle_steps = schedule.insertion.particle_count * schedule.fill
    rate = config["dem"]["particle_steps_per_core_second"] * threads
    return 10 + math.ceil(2.0 * particle_steps / rate / 60.0)


def liggghts_minutes(wildcards, threads):
    """Wall minutes a cluster job asks for: twice the estimate from the case's particle-steps."""
    schedule = plan_schedule(CASES[wildcards.case].scene)
    particle_steps = schedule.insertion.particle_count * schedule.total
    rate = config["dem"]["particle_steps_per_core_second"] * threads
    return 10 + math.ceil(2.0 * particle_steps / rate / 60.0)


def campaign_targets():
    """Everything the report shows: per-case figures and the campaign's figures and tables.

    The rivals' ranking only when a case dumps its contacts (stress.smk).
    """
    per_case = [rules.draw_drum.output.picture, *rules.plot_case.output]
    campaign = [
        *rules.plot_campaign.output,
        *rules.tabulate_cost.output,
        *rules.paper_figure.output,
        *(rules.rank_rivals.output if CONTACT_CASES else []),
    ]
    return expand(per_case, case=sorted(CASES)) + expand(campaign, campaign=CAMPAIGN)


BENCHMARKED_PER_CASE = (
    "render_deck",
    "run_liggghts",
    "coarse_grain_profiles",
    "draw_drum",
    "fit_profile",
    "plot_case",
)
"""Per-case rules with a benchmark file, whose costs the report tabulates."""


# Seconds of work each: on a cluster they run on the submitting host.
localrules:
    all,
    render_deck,
    fit_profile,
    judge_campaign,
    plot_case,
    plot_campaign,
    tabulate_cost,
    paper_figure,
