# The smoke campaign (make smoke, and the tests): the smoke drum (H = 10 d,
# about 350 grains) at three rotation rates. It checks that every
# step runs; H = 10 d is too small to trust the fitted creep length.
campaign:
  name: smoke
  groups:
    - scene: smoke
      label: h10
      sweep:
        drum.omega: [0.02, 0.03, 0.04]    # sqrt(g/d)

dem:
  dump_format: binary
  particle_steps_per_core_second: 3.0e+6

coarse_grain:
  strip_half_width: 3.0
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
  wall_margin: 1.0
