# The model fits: Eq. 11 to each case, then the campaign (gamma0 and lambda
# shared, Eq. 14 for theta(Omega), R against Eq. 17).


rule fit_profile:
    input:
        profiles=rules.coarse_grain_profiles.output.profiles,
        sidecar=rules.coarse_grain_profiles.output.sidecar,
    output:
        fit="results/fit_profile/{case}/fit.json",
    log:
        "logs/fit_profile/{case}.log",
    benchmark:
        "results/benchmarks/fit_profile/{case}.tsv"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=10,
    params:
        omega=case_omega,
        form=lookup(dpath="fit/form", within=config),
        wall_margin=lookup(dpath="fit/wall_margin", within=config),
    script:
        "../scripts/fit_profile.py"


rule judge_campaign:
    input:
        # With its stress where the run dumped contacts, so that creep_needs_nonlocal is judged.
        profiles=[judged_profile(case) for case in sorted(CASES)],
        sidecars=[judged_profile(case, "sidecar") for case in sorted(CASES)],
        diagnostics=expand(rules.run_liggghts.output.diagnostics, case=sorted(CASES)),
        variants=expand(
            rules.coarse_grain_variant.output.profiles,
            case=sorted(CASES),
            variant=VARIANTS,
        ),
    output:
        cases="results/judge_campaign/{campaign}/cases.csv",
        verdicts="results/judge_campaign/{campaign}/verdicts.csv",
        campaign="results/judge_campaign/{campaign}/campaign.json",
    log:
        "logs/judge_campaign/{campaign}.log",
    benchmark:
        "results/benchmarks/judge_campaign/{campaign}.tsv"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=20,
    params:
        cases=case_table(),
        wall_margin=lookup(dpath="fit/wall_margin", within=config),
        verdicts=config.get("verdicts", {}),
    script:
        "../scripts/judge_campaign.py"
