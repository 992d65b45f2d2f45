# The time step at 0.15 of the Rayleigh time, added to benchmarks/tradeoff.yaml's
# 0.06 (reference), 0.12 and 0.18: the largest step the advisor may give the
# paper-scale scene, whose faster impacts cap it at 0.1 Hertz times (0.158
# Rayleigh times there). Ten seeds (five left the decay length's shift
# inconclusive at 15%: -16.7% to +13.7%), and reference seed 1 again as a control
# of this day's machine speed: one rank of LIGGGHTS is deterministic, so it
# repeats the committed run step for step, and the ratio of its CPU seconds
# to the committed run's scales the new runs' cost to the table's. About
# 0.35 core-hours here (2026-12-20). From the repository root:
#
#   .venv/bin/snakemake --cores 2 --configfile benchmarks/tradeoff_timestep.yaml \
#       --directory /work/tradeoff-timestep-run -s Snakefile
#   .venv/bin/python benchmarks/tradeoff.py /work/tradeoff-timestep-run \
#       --from-runs benchmarks/results/tradeoff_runs.csv
campaign:
  name: tradeoff
  set:
    drum.omega: 0.02
  groups:
    - scene: default
      label: reference
      sweep:
        seed: [1]
    - scene: default
      label: timestep
      sweep:
        numerics.timestep_fraction: [0.15]
        seed: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]

dem:
  grains_per_rank: 10000    # one rank a case: two at a time use both cores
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
