# The paper's drum inside the model's domain: the scene of config/paper.yaml
# (H = 75 d, W = 2.33 d, half full of steel beads d = 3 mm, particle friction
# tan(10 deg) = 0.176, rotating frictional end plates) at rates where the
# model's finite-lambda flux (R^2 + lambda R + lambda^2/2 = R_17^2, with the
# measured lambda ~ 2.8 d and gamma0 ~ 0.63) puts R/lambda >= 3:
#   - three rates at H = 75 d, Omega = 0.0125-0.016 (Eq. 14, gamma0 against R,
#     R against Omega^(1/2)); the Froude number Omega^2 H stays <= 0.019;
#   - a second seed at Omega = 0.014 (the seed-to-seed scatter);
#   - H = 60 d at Omega = 0.016 (R_scaling's exponent of H; R/lambda ~ 3.5);
#   - frictionless end walls at Omega = 0.014 (the walls' share of theta);
#   - contact lists in every case (creep_needs_nonlocal, about +5% CPU).
# Every case runs at the advised time step (0.15 Rayleigh times), fills for
# 1.5 s (at rest by 1.2 s, docs/benchmarks.md), turns 0.45 revolutions of
# transient and averages until gamma0 is within 5% and theta within 1% at two
# checks in a row, at most 3 s (172 sqrt(d/g)). The three seed-1 rotating-wall cases at
# H = 75 d share one fill. From the fill the bed turns rigidly, avalanches
# at about 0.17 revolutions with its centroid 49-51 deg from the vertical,
# and relaxes over some 0.3 revolutions more: at 0.25 revolutions of
# transient the H = 60 d case (run first, and kept as it ran) was still
# drifting when its averaging ended, so the others turn 0.45.
# Size it first with
#   .venv/bin/python benchmarks/paper_domain.py --size --rate 1.5e6
# run it with
#   .venv/bin/snakemake --cores 2 --configfile config/paper_domain.yaml
# and judge it again from its committed case table with
#   .venv/bin/python -m drumflow judge benchmarks/results/paper_domain/cases.csv -o OUT
# Its results are committed in benchmarks/results/paper_domain/.
campaign:
  name: paperdomain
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
    numerics.timestep_fraction: 0.15   # advised (docs/tradeoff.md, section 7)
    numerics.dump_interval: {seconds: 0.07}
    # The fastest surface grains cross half of the default 0.25 d skin in 5
    # steps on this drum; at 0.75 d the lists are rebuilt every 14 steps and the
    # flowing bed runs 1.2-1.7 times as fast (benchmarks/dem_throughput.py
    # --from-run on a flowing restart, docs/benchmarks.md).
    numerics.neighbor_skin: 0.75
    phases.fill: {seconds: 1.5}
    phases.transient: {revolutions: 0.45}
    phases.average: {until_error: {gamma0: 0.05, theta: 0.01}, max: {seconds: 3.0}}
    output.contacts: true
  groups:
    - scene: default
      label: h75
      sweep:
        drum.omega: [0.0125, 0.014, 0.016]    # sqrt(g/d)
    - scene: default
      label: seed2
      set:
        seed: 2
      sweep:
        drum.omega: [0.014]
    - scene: default
      label: h60
      set:
        drum.radius: 60.0
        phases.transient: {revolutions: 0.25}    # as it ran: see above
      sweep:
        drum.omega: [0.016]
    - scene: default
      label: smooth
      set:
        drum.end_walls: frictionless
        friction.particle_end_wall: 0.0
      sweep:
        drum.omega: [0.014]

dem:
  grains_per_rank: 100000    # one rank a case: two cases at a time on two cores
  dump_format: binary
  particle_steps_per_core_second: 1.5e+6    # this drum while it flows, two runs side by side (docs/benchmarks.md)

coarse_grain:
  strip_half_width: 5.0
  kernel: heaviside
  kernel_width: 0.5
  z_top: 0.0

analysis_variants:
  gaussian_kernel: {kernel: gaussian}
  mean_surface: {surface_reference: mean}

fit:
  form: asymptotic
  wall_margin: 1.5
