# Snakemake reads this workflow profile by itself (profiles/default beside the
# Snakefile). A workflow stopped with Ctrl-C can leave a job that Snakemake
# marks incomplete; rerunning it is safe here, since run_liggghts resumes from
# its newest restart file and every other rule is seconds of work.
rerun-incomplete: true
