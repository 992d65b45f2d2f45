# The MPI-ranks knob of benchmarks/tradeoff.yaml: its reference case (the
# default drum at Omega = 0.02, about 1540 grains) on two ranks instead of
# one, three seeds. Each run takes both cores. From the repository root:
#
#   .venv/bin/snakemake --cores 2 --configfile benchmarks/tradeoff_ranks.yaml \
#       --directory /work/tradeoff-ranks-run -s Snakefile results/judge_campaign/ranks/campaign.json
campaign:
  name: ranks
  set:
    drum.omega: 0.02
  groups:
    - scene: default
      label: two
      sweep:
        seed: [1, 2, 3]

dem:
  grains_per_rank: 800      # two ranks for the default drum's 1540 grains
  dump_format: binary
  particle_steps_per_core_second: 3.0e+6

coarse_grain:
  strip_half_width: 3.0     # d
  kernel: heaviside
  kernel_width: 0.5         # d
  z_top: 0.0

fit:
  form: asymptotic
  wall_margin: 1.5          # d
