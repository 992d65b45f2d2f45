# The demo campaign (config/config.yaml, 9 cases) with the averaging asked for
# by its error instead of its length: each case averages until the fit's
# gamma0 error is at most 5% and theta's 1%, for at most the demo's own 2.6 s.
# The decks are the demo's but for phases.average, so up to its stop each run
# follows the demo's trajectory step for step, and the comparison with the
# demo as given is paired. Run it with
#   .venv/bin/snakemake --cores 2 --configfile benchmarks/until_error.yaml \
#       --directory /work/until-error-run
# and compare with the demo as given (benchmarks/until_error.py).
campaign:
  name: untilerror
  set:
    phases.average: {until_error: {gamma0: 0.05, theta: 0.01}, max: {seconds: 2.6}}
  groups:
    - scene: default
      label: h20
      sweep:
        drum.omega: [0.01, 0.02, 0.03, 0.04]    # sqrt(g/d)
    - scene: default
      label: h20e
      sweep:
        drum.omega: [0.02]
        grains.restitution: [0.3, 0.9]
    - scene: default
      label: size
      set:
        phases.fill: {seconds: 1.6}    # the larger drums take longer to fill and settle
      sweep:
        drum.omega: [0.02]
        drum.radius: [15.0, 30.0, 40.0]    # H (d)

dem:
  dump_format: binary
  particle_steps_per_core_second: 3.0e+6

coarse_grain:
  strip_half_width: 3.0
  kernel: heaviside
  kernel_width: 0.5
  z_top: 0.0

analysis_variants:
  gaussian_kernel: {kernel: gaussian}
  mean_surface: {surface_reference: mean}

fit:
  form: asymptotic
  wall_margin: 1.5
