# Post-processing of each run: depth profiles at the drum centre, and a picture.


# The dumps are read from dumps/ beside the run's diagnostics.json; they are
# not declared (see run_liggghts).
rule coarse_grain_profiles:
    input:
        diagnostics=rules.run_liggghts.output.diagnostics,
        scene=rules.render_deck.output.scene,
    output:
        profiles="results/coarse_grain_profiles/{case}/profiles.csv",
        sidecar="results/coarse_grain_profiles/{case}/profiles.json",
    log:
        "logs/coarse_grain_profiles/{case}.log",
    benchmark:
        "results/benchmarks/coarse_grain_profiles/{case}.tsv"
    threads: 1
    resources:
        mem_mb=4000,
        runtime=60,
    params:
        settings=lookup(dpath="coarse_grain", within=config),
    script:
        "../scripts/coarse_grain_profiles.py"


# The same run coarse-grained with another analysis choice (config
# analysis_variants: another kernel, another surface reference); the judge
# adds half the spread of every measured quantity over them to its
# systematic error.
rule coarse_grain_variant:
    input:
        diagnostics=rules.run_liggghts.output.diagnostics,
        scene=rules.render_deck.output.scene,
    output:
        profiles="results/coarse_grain_variant/{case}/{variant}/profiles.csv",
        sidecar="results/coarse_grain_variant/{case}/{variant}/profiles.json",
    log:
        "logs/coarse_grain_variant/{case}/{variant}.log",
    benchmark:
        "results/benchmarks/coarse_grain_variant/{case}/{variant}.tsv"
    threads: 1
    resources:
        mem_mb=4000,
        runtime=60,
    params:
        settings=variant_settings,
    script:
        "../scripts/coarse_grain_profiles.py"


rule draw_drum:
    input:
        diagnostics=rules.run_liggghts.output.diagnostics,
        scene=rules.render_deck.output.scene,
    output:
        picture=report(
            "results/draw_drum/{case}/drum.png",
            caption="../report/drum.rst",
            category="Cases",
            subcategory="{case}",
            labels={"case": "{case}", "figure": "drum coloured by speed"},
        ),
    log:
        "logs/draw_drum/{case}.log",
    benchmark:
        "results/benchmarks/draw_drum/{case}.tsv"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=10,
    params:
        strip_half_width=lookup(dpath="coarse_grain/strip_half_width", within=config),
    script:
        "../scripts/draw_drum.py"
