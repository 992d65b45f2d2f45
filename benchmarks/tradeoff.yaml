# Speed against accuracy, knob by knob (benchmarks/tradeoff.py): the default
# drum (H = 20 d, W = 2.33 d, rotating frictional end plates, e = 0.6,
# E = 5 MPa, Hertz, time step 0.06 of the Rayleigh time) at Omega = 0.02,
# and each knob moved away from it alone (the time step to 0.12 and 0.18).
# The reference has six seeds; each other setting five (three for H = 30 d and E = 50 MPa, two for E = 500 MPa,
# the costly ones), and the seed-to-seed scatter they share, pooled over
# every setting, is what each shift is judged against. The coarse-graining
# kernel is varied on the reference runs by benchmarks/tradeoff.py itself,
# the averaging time on the five reference seeds of config/decide.yaml (8 s
# of averaging, cut into windows), and the MPI ranks in
# benchmarks/tradeoff_ranks.yaml.
# About 2.5 core-hours. From the repository root:
#
#   .venv/bin/snakemake --cores 2 --configfile benchmarks/tradeoff.yaml \
#       --directory /work/tradeoff-run -s Snakefile
#   .venv/bin/python benchmarks/tradeoff.py /work/tradeoff-run
campaign:
  name: tradeoff
  set:
    drum.omega: 0.02
  groups:
    - scene: default
      label: reference
      sweep:
        seed: [1, 2, 3, 4, 5, 6]
    - scene: default
      label: size
      sweep:
        drum.radius: [12.0]
        seed: [1, 2, 3, 4, 5]
    - scene: default
      label: bigdrum
      sweep:
        drum.radius: [30.0]
        seed: [1, 2, 3]
    - scene: default
      label: soft
      sweep:
        grains.youngs_modulus_pa: [5.0e+5]
        seed: [1, 2, 3, 4, 5]
    - scene: default
      label: stiff
      sweep:
        grains.youngs_modulus_pa: [5.0e+7]
        seed: [1, 2, 3]
    - scene: default
      label: stiffer
      sweep:
        grains.youngs_modulus_pa: [5.0e+8]
        seed: [1, 2]
    - scene: default
      label: restitution
      sweep:
        grains.restitution: [0.1, 0.3, 0.9, 0.99]
        seed: [1, 2, 3, 4, 5]
    - scene: default
      label: smooth
      set:
        drum.end_walls: frictionless
        friction.particle_end_wall: 0.0
      sweep:
        seed: [1, 2, 3, 4, 5]
    - scene: default
      label: periodic
      set:
        drum.end_walls: periodic
        friction.particle_end_wall: null
      sweep:
        seed: [1, 2, 3, 4, 5]
    - scene: default
      label: rolling
      sweep:
        friction.rolling: [0.05]
        seed: [1, 2, 3, 4, 5]
    - scene: default
      label: timestep
      sweep:
        numerics.timestep_fraction: [0.12, 0.18]
        seed: [1, 2, 3, 4, 5]
    - scene: default
      label: hooke
      set:
        grains.contact_model: hooke
      sweep:
        seed: [1, 2, 3, 4, 5]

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
