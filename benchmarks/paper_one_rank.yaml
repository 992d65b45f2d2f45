# One case of config/paper.yaml (Omega = 0.004 sqrt(g/d), 21,931 grains) at
# the settings of benchmarks/paper_until_error.yaml (0.25 revolutions of
# transient, then averaging until gamma0 is within 5% and theta within 1% at
# two checks in a row, at most 4 s), with two changes:
#   - one MPI rank instead of two: on this machine two ranks of this deck ran
#     at 1.1e6 particle-steps per core-second on 2026-12-20 and one rank at
#     the rate dem_throughput.py measures (docs/tradeoff.md, section 7);
#   - a fill of 1.5 s instead of 3 s: the bed was at rest (kinetic energy
#     1e-8 m g d per grain) by step 60,000 of the 3 s fill's 154,714, and the
#     runner checks that the fill settled.
# Run it on one rank with
#   .venv/bin/snakemake --cores 1 --configfile benchmarks/paper_one_rank.yaml \
#       --set-threads run_liggghts=1 fill_drum=1 --directory /work/paper-one-rank \
#       results/judge_campaign/paperone/campaign.json
# and summarise it with
#   .venv/bin/python benchmarks/paper_case.py /work/paper-one-rank benchmarks/paper_one_rank.yaml \
#       -o benchmarks/results/advised/paper_one_rank.json
campaign:
  name: paperone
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
        phases.fill: {seconds: 1.5}      # at rest by 1.2 s of the 3 s (docs/benchmarks.md)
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
