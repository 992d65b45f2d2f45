# drumflow: rotating-drum DEM campaigns against the Bonamy-Mills model.
# Scenes -> LIGGGHTS decks -> runs -> depth profiles (and stress) -> fits -> report.
# The rules live in workflow/rules/, the glue scripts in workflow/scripts/.
from snakemake.utils import min_version

min_version("9.0")


configfile: "config/config.yaml"


report: "workflow/report/workflow.rst"


include: "workflow/rules/common.smk"
include: "workflow/rules/dem.smk"
include: "workflow/rules/profiles.smk"
include: "workflow/rules/stress.smk"
include: "workflow/rules/fit.smk"
include: "workflow/rules/report.smk"


rule all:
    default_target: True
    input:
        campaign_targets(),
