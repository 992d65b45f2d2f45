# The default campaign (make demo): the default drum (H = 20 d, about 1400
# grains between rotating frictional end plates) at four rotation rates with
# restitution 0.6; at Omega = 0.02 with restitution 0.3 and 0.9, so that the
# report can judge whether gamma0 depends on the restitution; and at
# Omega = 0.02 in drums of H = 15, 30 and 40 d (790 to 5720 grains), so that
# R_scaling tests the exponent of H as well as that of Omega. About 1.5
# minutes of LIGGGHTS per H = 20 d case on one core, 6 for H = 40 d.
campaign:
  name: demo
  groups:
    - scene: default
      label: h20
      set:
        # A quarter turn at every rate, instead of the scene's 1.6 s: at
        # Omega = 0.01 those were 0.9 rad, and the bed still reached its
        # angle of repose (about 0.6 rad of rigid turning), so that the run
        # was not steady and theta_linear_in_omega had too few rates.
        phases.transient: {revolutions: 0.25}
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
  particle_steps_per_core_second: 3.0e+6    # measured here: docs/workflow.md

coarse_grain:
  strip_half_width: 3.0     # d
  kernel: heaviside
  kernel_width: 0.5         # d
  z_top: 0.0                # bins below the free surface only

# The same runs coarse-grained with other analysis choices: half the spread of
# each verdict's measured quantity over them joins its systematic error.
analysis_variants:
  gaussian_kernel: {kernel: gaussian}
  mean_surface: {surface_reference: mean}

fit:
  form: asymptotic          # the paper's Eq. 11
  wall_margin: 1.5          # d
