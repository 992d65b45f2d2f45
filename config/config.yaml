# The default campaign (make demo): the default drum (H = 20 d, about 1400
# grains between rotating frictional end plates) at four rotation rates with
# restitution 0.6, and at Omega = 0.02 with restitution 0.3 and 0.9, so that
# the report can judge whether gamma0 depends on the restitution. About 2
# minutes of LIGGGHTS per case on one core.
campaign:
  name: demo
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

dem:
  dump_format: binary
  particle_steps_per_core_second: 3.0e+6    # measured here: docs/workflow.md

coarse_grain:
  strip_half_width: 3.0     # d
  kernel: heaviside
  kernel_width: 0.5         # d
  z_top: 0.0                # bins below the free surface only

fit:
  form: asymptotic          # the paper's Eq. 11
  wall_margin: 1.5          # d
