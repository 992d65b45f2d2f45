# Snakemake profile for a SLURM cluster (snakemake-executor-plugin-slurm):
#
#   snakemake --profile profiles/slurm --configfile config/paper.yaml \
#       --default-resources slurm_partition=YOUR_PARTITION slurm_account=YOUR_ACCOUNT
#
# Each LIGGGHTS run is one SLURM job of one task with `threads` CPUs, and the
# runner starts that many MPI ranks with mpirun inside it (the rule's threads
# are its ranks). Set the ranks per case here, or on the command line with
# --set-threads run_liggghts=N. The runtime each run_liggghts job asks for is
# estimated from its particle-steps (workflow/rules/common.smk), so a bigger
# drum asks for more time. A fill that several cases share (fill_drum,
# dem.share_fills) is a LIGGGHTS job of its own, sized the same way. The cheap per-case and campaign rules run on the
# submitting host (localrules in workflow/rules/common.smk).
executor: slurm
jobs: 50
latency-wait: 60
rerun-incomplete: true
printshellcmds: true
default-resources:
  mem_mb: 2000
  runtime: 30
set-threads:
  run_liggghts: 8
  fill_drum: 8
  coarse_grain_profiles: 1
set-resources:
  run_liggghts:
    mem_mb: 8000
  fill_drum:
    mem_mb: 8000
  coarse_grain_profiles:
    mem_mb: 16000
    runtime: 120
