# Figures and tables of the report (snakemake --report results/report.html).


rule plot_case:
    input:
        profiles=rules.coarse_grain_profiles.output.profiles,
        sidecar=rules.coarse_grain_profiles.output.sidecar,
        fit=rules.fit_profile.output.fit,
        diagnostics=rules.run_liggghts.output.diagnostics,
        scene=rules.render_deck.output.scene,
    output:
        velocity=report(
            "results/plot_case/{case}/velocity.png",
            caption="../report/velocity.rst",
            category="Cases",
            subcategory="{case}",
            labels={"case": "{case}", "figure": "velocity profile"},
        ),
        fields=report(
            "results/plot_case/{case}/fields.png",
            caption="../report/fields.rst",
            category="Cases",
            subcategory="{case}",
            labels={"case": "{case}", "figure": "volume fraction and temperature"},
        ),
        series=report(
            "results/plot_case/{case}/series.png",
            caption="../report/series.rst",
            category="Cases",
            subcategory="{case}",
            labels={"case": "{case}", "figure": "run time series"},
        ),
        diagnostics=report(
            "results/plot_case/{case}/diagnostics.html",
            caption="../report/diagnostics.rst",
            category="Cases",
            subcategory="{case}",
            labels={"case": "{case}", "figure": "diagnostics"},
        ),
    log:
        "logs/plot_case/{case}.log",
    benchmark:
        "results/benchmarks/plot_case/{case}.tsv"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=10,
    script:
        "../scripts/plot_case.py"


rule plot_campaign:
    input:
        campaign=rules.judge_campaign.output.campaign,
        verdicts=rules.judge_campaign.output.verdicts,
    output:
        # The front page's verdict table: workflow/report/workflow.rst takes it in, so it is no result of its own.
        landing="results/plot_campaign/{campaign}/landing.html",
        theta=report(
            "results/plot_campaign/{campaign}/theta.png",
            caption="../report/theta.rst",
            category="Campaign",
            labels={"figure": "theta against Omega (Eq. 14)"},
        ),
        thickness=report(
            "results/plot_campaign/{campaign}/thickness.png",
            caption="../report/thickness.rst",
            category="Campaign",
            labels={"figure": "R against H Omega^1/2 (Eq. 17)"},
        ),
        parameters=report(
            "results/plot_campaign/{campaign}/parameters.html",
            caption="../report/parameters.rst",
            category="Campaign",
            labels={"figure": "fitted parameters"},
        ),
        verdicts=report(
            "results/plot_campaign/{campaign}/verdicts.html",
            caption="../report/verdicts.rst",
            category="Campaign",
            labels={"figure": "verdicts on the model's claims"},
        ),
        reference=report(
            "results/plot_campaign/{campaign}/reference.html",
            caption="../report/reference.rst",
            category="Campaign",
            labels={"figure": "reference values"},
        ),
    log:
        "logs/plot_campaign/{campaign}.log",
    threads: 1
    resources:
        mem_mb=1000,
        runtime=10,
    script:
        "../scripts/plot_campaign.py"


rule tabulate_cost:
    input:
        **{
            step: expand(getattr(rules, step).benchmark, case=sorted(CASES))
            for step in BENCHMARKED_PER_CASE
        },
        coarse_grain_stress=expand(
            rules.coarse_grain_stress.benchmark, case=CONTACT_CASES
        ),
        # Each shared fill once: the runs that branch from it do not count it.
        fill_drum=expand(rules.fill_drum.benchmark, fill=sorted(FILLS)),
        judge_campaign=rules.judge_campaign.benchmark,
        rank_rivals=rules.rank_rivals.benchmark if CONTACT_CASES else [],
        # The runs' CPU seconds are the runner's (cpu_time_s); their benchmarks' are the cross-check.
        diagnostics=expand(rules.run_liggghts.output.diagnostics, case=sorted(CASES)),
    output:
        cost=report(
            "results/tabulate_cost/{campaign}/cost.html",
            caption="../report/cost.rst",
            category="Campaign",
            labels={"figure": "CPU seconds per rule"},
        ),
    log:
        "logs/tabulate_cost/{campaign}.log",
    threads: 1
    resources:
        mem_mb=500,
        runtime=5,
    params:
        cases={
            **{step: sorted(CASES) for step in BENCHMARKED_PER_CASE},
            "coarse_grain_stress": CONTACT_CASES,
            "fill_drum": sorted(FILLS),
        },
    script:
        "../scripts/tabulate_cost.py"


rule paper_figure:
    output:
        figure=report(
            "results/paper_figure/{campaign}/fig2.png",
            caption="../report/paper.rst",
            category="Paper",
            labels={"figure": "Fig. 2 theory curves"},
        ),
    log:
        "logs/paper_figure/{campaign}.log",
    threads: 1
    resources:
        mem_mb=500,
        runtime=5,
    script:
        "../scripts/paper_figure.py"
