# One case of the paper's drum (config/paper.yaml at Omega = 0.004) with a
# short averaging phase: it checks that a paper-scale deck fills as asked,
# turns in the rolling regime, reaches its steady flow angle within the
# transient and goes through coarse-graining and the fits, in about 35
# minutes on 2 cores instead of the 60 of a full case. The averaging (2 s,
# 114 sqrt(d/g)) is a fifth of the campaign's, so its error bars are wider.
# Run it from the repository root (docs/benchmarks.md, "Paper-scale check"):
#
#   .venv/bin/snakemake --cores 2 --configfile benchmarks/paper_check.yaml \
#       --directory /tmp/paper_check -s Snakefile
campaign:
  name: papercheck
  groups:
    - scene: default
      label: steel
      set:
        drum.radius: 75.0
        drum.thickness: 2.33
        drum.fill_fraction: 0.5
        grains.diameter_m: 0.003
        grains.density_kg_m3: 7800.0
        friction.particle_particle: 0.176
        friction.particle_end_wall: 0.176
        friction.particle_drum: 0.8
        numerics.packing_fraction: 0.561
        phases.fill: {seconds: 3.0}
        phases.transient: {revolutions: 0.2}
        phases.average: {seconds: 2.0}
        numerics.dump_interval: {seconds: 0.035}
      sweep:
        drum.omega: [0.004]

dem:
  dump_format: binary
  particle_steps_per_core_second: 3.0e+6

coarse_grain:
  strip_half_width: 5.0
  kernel: heaviside
  kernel_width: 0.5
  z_top: 0.0

fit:
  form: asymptotic
  wall_margin: 1.5
