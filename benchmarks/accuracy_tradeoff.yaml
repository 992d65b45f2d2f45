# Speed against accuracy in the DEM: the default drum at Omega = 0.02 with
# the time step at 0.03-0.18 of the Rayleigh time (0.18 is the Hertz bound
# here), ten times stiffer grains, and two more seeds of the deck's own
# settings to show the run-to-run scatter the others are judged against.
# About 7 minutes on 2 cores. From the repository root:
#
#   .venv/bin/snakemake --cores 2 --configfile benchmarks/accuracy_tradeoff.yaml \
#       --directory /tmp/tradeoff -s Snakefile
#   .venv/bin/python benchmarks/accuracy_tradeoff.py /tmp/tradeoff
campaign:
  name: tradeoff
  set:
    drum.omega: 0.02
  groups:
    - scene: default
      label: dt
      sweep:
        numerics.timestep_fraction: [0.03, 0.06, 0.12, 0.18]
    - scene: default
      label: replica
      sweep:
        seed: [2, 3]
    - scene: default
      label: stiff
      sweep:
        grains.youngs_modulus_pa: [5.0e+7]

dem:
  dump_format: binary
  particle_steps_per_core_second: 3.0e+6

coarse_grain:
  strip_half_width: 3.0
  kernel: heaviside
  kernel_width: 0.5
  z_top: 0.0

fit:
  form: asymptotic
  wall_margin: 1.5
