# DEM: render each case's LIGGGHTS deck, fill the drums that cases share, then run
# each case (resumably, from its shared fill if it has one, or from the flowing
# bed of the case its group's branch_from names) on MPI ranks.


rule render_deck:
    input:
        scene=case_scene_file,
    output:
        scene="results/render_deck/{case}/scene.json",
    log:
        "logs/render_deck/{case}.log",
    benchmark:
        "results/benchmarks/render_deck/{case}.tsv"
    threads: 1
    resources:
        mem_mb=500,
        runtime=5,
    params:
        overrides=case_overrides,
        dump_format=lookup(dpath="dem/dump_format", within=config),
    script:
        "../scripts/render_deck.py"


# One LIGGGHTS run of the fill alone, at rest up to its restart, for the cases
# that share its fill key (FILLS in common.smk, dem.share_fills); each of them
# then branches from its restart (dem_cases.fills). As for run_liggghts below,
# only the completion marker fill.json is declared: never restart/.
rule fill_drum:
    input:
        scene=fill_scene,
    output:
        fill="results/fill_drum/{fill}/fill.json",
    log:
        "logs/fill_drum/{fill}.log",
    benchmark:
        "results/benchmarks/fill_drum/{fill}.tsv"
    threads: fill_ranks
    resources:
        mem_mb=2000,
        runtime=fill_minutes,
    script:
        "../scripts/fill_drum.py"


# Only diagnostics.json (the runner's completion marker) is declared. Snakemake
# deletes a job's declared outputs before it runs the job again, and the
# dumps/ and restart/ folders beside it must survive a kill: run again, the
# job resumes LIGGGHTS from the newest restart file and keeps the frames it
# had already written. Never declare dumps/ or restart/ as outputs.
# The MPI ranks are the job's threads: one per dem.grains_per_rank grains,
# capped by --cores locally, and set per cluster job with
# --set-threads run_liggghts=N (profiles/slurm/).
rule run_liggghts:
    input:
        scene=rules.render_deck.output.scene,
        fill=case_fill,
        parent=case_parent,
    output:
        diagnostics="results/run_liggghts/{case}/diagnostics.json",
    log:
        "logs/run_liggghts/{case}.log",
    benchmark:
        "results/benchmarks/run_liggghts/{case}.tsv"
    threads: liggghts_ranks
    resources:
        mem_mb=2000,
        runtime=liggghts_minutes,
    script:
        "../scripts/run_liggghts.py"
