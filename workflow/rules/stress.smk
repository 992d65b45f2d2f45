# Stress from the contact lists (docs/stress.md), for the cases whose scene
# dumps them (output.contacts; a campaign sets it with
# `set: {output.contacts: true}`), and Bonamy-Mills ranked against local
# mu(I) and non-local fluidity on them. A case without contacts gets no job
# here; a campaign without any gets no rank_rivals. The cases are
# common.smk's CONTACT_CASES.


# The same dumps as coarse_grain_profiles (beside diagnostics.json, not
# declared: see run_liggghts), with the same coarse-graining settings, and the
# contact lists of the averaging phase written beside them.
rule coarse_grain_stress:
    input:
        diagnostics=rules.run_liggghts.output.diagnostics,
        scene=rules.render_deck.output.scene,
    output:
        profiles="results/coarse_grain_stress/{case}/profiles.csv",
        sidecar="results/coarse_grain_stress/{case}/profiles.json",
    log:
        "logs/coarse_grain_stress/{case}.log",
    benchmark:
        "results/benchmarks/coarse_grain_stress/{case}.tsv"
    wildcard_constraints:
        case="|".join(re.escape(name) for name in CONTACT_CASES) or "(?!)",
    threads: 1
    resources:
        mem_mb=4000,
        runtime=60,
    params:
        settings=lookup(dpath="coarse_grain", within=config),
    script:
        "../scripts/coarse_grain_stress.py"


rule rank_rivals:
    input:
        profiles=expand(rules.coarse_grain_stress.output.profiles, case=CONTACT_CASES),
        sidecars=expand(rules.coarse_grain_stress.output.sidecar, case=CONTACT_CASES),
    output:
        cases="results/rank_rivals/{campaign}/cases.csv",
        comparison="results/rank_rivals/{campaign}/comparison.csv",
        detail="results/rank_rivals/{campaign}/comparison_detail.csv",
        taberlet="results/rank_rivals/{campaign}/taberlet.csv",
        table=report(
            "results/rank_rivals/{campaign}/comparison.html",
            caption="../report/rivals.rst",
            category="Rivals",
            labels={
                "figure": "Bonamy-Mills against local mu(I) and non-local fluidity"
            },
        ),
        profiles=report(
            "results/rank_rivals/{campaign}/rivals_profiles.png",
            caption="../report/rivals_profiles.rst",
            category="Rivals",
            labels={"figure": "the three models on the velocity profiles (log scale)"},
        ),
        mu_of_I=report(
            "results/rank_rivals/{campaign}/mu_of_I.png",
            caption="../report/mu_of_I.rst",
            category="Rivals",
            labels={"figure": "mu against I, every case and depth"},
        ),
        wall_share=report(
            "results/rank_rivals/{campaign}/wall_share.png",
            caption="../report/wall_share.rst",
            category="Rivals",
            labels={"figure": "the end walls' share of the downhill load"},
        ),
    log:
        "logs/rank_rivals/{campaign}.log",
    benchmark:
        "results/benchmarks/rank_rivals/{campaign}.tsv"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=20,
    params:
        cases=[row for row in case_table() if row["case"] in CONTACT_CASES],
        wall_margin=lookup(dpath="fit/wall_margin", within=config),
    script:
        "../scripts/rank_rivals.py"
