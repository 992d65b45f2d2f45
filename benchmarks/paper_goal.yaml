# The issue's goal run: one case of config/paper.yaml (Omega = 0.004
# sqrt(g/d), 21,931 grains) at the advisor's settings for 15% on gamma0,
# theta and the creep decay (python -m dem_cases advise
# benchmarks/scenes/paper.yaml --tolerance 0.15: a time step of 0.15
# Rayleigh times instead of 0.06, and 2 s of averaging instead of 10 s),
# with what benchmarks/paper_until_error.yaml found this drum needs to be
# steady, which the advice does not cover:
#   - 0.30 revolutions of transient instead of 0.2 (at 0.25 the bed was
#     still drifting when the averaging ended: docs/tradeoff.md, section 7);
#   - averaging until gamma0 is within 5% and theta within 1% at two checks
#     in a row, at most 4 s (twice the advised 2 s);
# and two changes of cost alone:
#   - a fill of 1.5 s instead of 3 s: the bed was at rest (kinetic energy
#     1e-8 m g d per grain) by 1.2 s of the 3 s fill (docs/benchmarks.md),
#     and the runner checks that the fill settled;
#   - one MPI rank: one core-hour buys more particle-steps on one rank than
#     on two (docs/benchmarks.md).
# Run it with
#   .venv/bin/snakemake --cores 1 --configfile benchmarks/paper_goal.yaml \
#       --set-threads run_liggghts=1 --directory /work/paper-goal2 \
#       results/judge_campaign/papergoal/campaign.json
# and summarise it with
#   .venv/bin/python benchmarks/paper_case.py /work/paper-goal2 benchmarks/paper_goal.yaml \
#       -o benchmarks/results/advised/paper_goal.json
campaign:
  name: papergoal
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
        phases.transient: {revolutions: 0.30}
        phases.average: {until_error: {gamma0: 0.05, theta: 0.01}, max: {seconds: 4.0}}
        numerics.dump_interval: {seconds: 0.07}
        numerics.timestep_fraction: 0.15   # advised (docs/tradeoff.md, section 7); 0.06 as given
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
