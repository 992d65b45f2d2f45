# config/decide.yaml at the advisor's settings: the same 26 cases, each moved
# to the cheapest settings whose measured shifts on gamma0, theta and the
# creep decay length stay within 15% at 95% (python -m dem_cases advise,
# docs/tradeoff.md), from the tradeoff table as it stood when this campaign
# ran (benchmarks/results/advised/tradeoff_used.csv). At 5% the table
# certifies no cheaper setting (five seeds resolve gamma0 to about +-7%), at
# 10% it halves the averaging (1.5x). Its verdicts and CPU against decide's:
# benchmarks/results/advised/ and docs/tradeoff.md. Run it with
#   .venv/bin/snakemake --cores 2 --configfile config/decide_advised.yaml
# and compare with
#   .venv/bin/python benchmarks/advised_goal.py DECIDE_DIR ADVISED_DIR
campaign:
  name: advised
  advise:
    tolerance: 0.15
    quantities: [gamma0, theta, decay_length]
    table: benchmarks/results/advised/tradeoff_used.csv
  set:
    phases.transient: {seconds: 2.5}
    phases.average: {seconds: 8.0}
  groups:
    - scene: default
      label: h20
      sweep:
        drum.omega: [0.005, 0.01, 0.015, 0.02, 0.03, 0.04]    # sqrt(g/d)
        seed: [1, 2]
    - scene: default
      label: size
      sweep:
        drum.omega: [0.02]
        drum.radius: [15.0, 30.0]    # H (d); 40 d did not fit in the 2 hours (see above)
        seed: [1, 2]
    - scene: default
      label: restitution
      sweep:
        drum.omega: [0.02]
        grains.restitution: [0.1, 0.3, 0.9, 0.99]
    - scene: default
      label: seeds
      sweep:
        drum.omega: [0.02]
        seed: [3, 4, 5]
    - scene: default
      label: smooth
      set:
        drum.end_walls: frictionless
        friction.particle_end_wall: 0.0
      sweep:
        drum.omega: [0.01, 0.02, 0.04]

dem:
  grains_per_rank: 10000    # one rank a case: two cases at a time use both cores better than one on two
  dump_format: binary
  particle_steps_per_core_second: 3.0e+6    # measured here: docs/workflow.md

coarse_grain:
  strip_half_width: 3.0     # d
  kernel: heaviside
  kernel_width: 0.5         # d
  z_top: 0.0

# The same runs coarse-grained with other analysis choices: half the spread of
# each verdict's measured quantity over them joins its systematic error.
analysis_variants:
  gaussian_kernel: {kernel: gaussian}
  mean_surface: {surface_reference: mean}

fit:
  form: asymptotic
  wall_margin: 1.5          # d
