# The campaign sized to decide (issue: verdicts a referee would sign): the
# largest these 2-core machines run in about 2 hours. The default drum's
# grains (H = 20 d, W = 2.33 d, rotating frictional end plates), with
#   - six rotation rates at H = 20 d, two seeds each (Eq. 14, gamma0 against
#     R and theta, R against Omega^(1/2));
#   - two more drum sizes, H = 15 and 30 d, at Omega = 0.02, two seeds each
#     (R_scaling's exponent of H, the finite-size effect); H = 40 d was
#     dropped when the shared machine ran it at a third of its measured speed;
#   - five restitutions at Omega = 0.02, H = 20 d (gamma0 against the
#     restitution at one Omega and one H);
#   - five seeds of the reference case (H = 20 d, Omega = 0.02, e = 0.6) in
#     all, for the seed-to-seed scatter;
#   - frictionless end walls at three rates (what the end walls do to theta).
# Every case averages 8 s (457 sqrt(d/g)) after a 2.5 s transient: 26 cases,
# 5,500 core-seconds of LIGGGHTS estimated at 4.2e6 particle-steps per second.
# Run it with
#   .venv/bin/snakemake --cores 2 --configfile config/decide.yaml
# and judge it again from its case table with
#   .venv/bin/python -m drumflow judge results/judge_campaign/decide/cases.csv -o OUT
# Its results are committed in benchmarks/results/verdicts/.
campaign:
  name: decide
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
