# One case of config/paper.yaml (Omega = 0.004 sqrt(g/d), 21,931 grains) at
# the advisor's settings for 15% on gamma0, theta and the creep decay
# (python -m dem_cases advise: 2 s of averaging instead of 10 s; nothing else
# is admissible for this scene), with two changes the advice does not cover.
# The run at the advice alone (benchmarks/paper_advised.yaml) was not steady
# after 0.2 revolutions of transient, so:
#   - the transient is 0.25 revolutions;
#   - the averaging runs until the profile is steady with gamma0's error at
#     most 5% and theta's 1%, at two checks in a row (docs/dem.md), for at
#     most 4 s, twice the advised 2 s.
# Its most is 1.38 core-hours (python -m dem_cases check), against 1.83 as given.
# Run it on two ranks with
#   .venv/bin/snakemake --cores 2 --configfile benchmarks/paper_until_error.yaml \
#       --set-threads run_liggghts=2 --directory /work/paper-until-error \
#       results/judge_campaign/paperuntil/campaign.json
campaign:
  name: paperuntil
  groups:
    - scene: default
      label: steel
      set:
        drum.radius: 75.0                  # H (d)
        drum.thickness: 2.33               # W (d)
        drum.fill_fraction: 0.5
        grains.diameter_m: 0.003
        grains.density_kg_m3: 7800.0       # steel
        friction.particle_particle: 0.176  # tan(Phi_m), Phi_m = 10 deg
        friction.particle_end_wall: 0.176
        friction.particle_drum: 0.8
        numerics.packing_fraction: 0.561   # measured: 0.517 filled 0.461 (docs/dem.md)
        phases.fill: {seconds: 3.0}
        # The bed turns rigidly until it reaches its angle of repose, about
        # 0.6 rad of rotation (10 s at Omega = 0.001), then the flow settles:
        # 0.2 turns is 1.26 rad at every rate (docs/workflow.md).
        phases.transient: {revolutions: 0.25}
        phases.average: {until_error: {gamma0: 0.05, theta: 0.01}, max: {seconds: 4.0}}
        numerics.dump_interval: {seconds: 0.07}
      sweep:
        drum.omega: [0.004]    # sqrt(g/d)

dem:
  dump_format: binary
  particle_steps_per_core_second: 3.0e+6

coarse_grain:
  strip_half_width: 5.0
  kernel: heaviside
  kernel_width: 0.5
  z_top: 0.0

# The same runs coarse-grained with other analysis choices: half the spread of
# each verdict's measured quantity over them joins its systematic error.
analysis_variants:
  gaussian_kernel: {kernel: gaussian}
  mean_surface: {surface_reference: mean}

fit:
  form: asymptotic
  wall_margin: 1.5
