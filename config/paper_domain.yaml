# The paper's drum inside the model's domain: the scene of config/paper.yaml
# (H = 75 d, W = 2.33 d, half full of steel beads d = 3 mm, particle friction
# tan(10 deg) = 0.176, rotating frictional end plates).
#
# Where the domain is on this drum (benchmarks/results/archive/paper_domain_first/README.md,
# the first campaign of 2026-12-21): at Omega = 0.0125-0.016 lambda was
# 3.5-3.9 d, close to the paper's 3.62, and R/lambda stayed at 2.5-2.9. With
# lambda = 3.8 d and gamma0 = 0.735 the finite-lambda flux relation
# (R^2 + lambda R + lambda^2/2 = R_17^2) puts R/lambda = 3 near Omega = 0.017
# at H = 75 d, and the rolling regime ends at the Froude number
# Omega^2 H = 0.03, Omega = 0.02: the domain is the band Omega = 0.017-0.02.
# So this campaign turns the drum at
#   - Omega = 0.0187 from the fill, with seeds 1 and 2 (the seed-to-seed
#     scatter), each filling the drum itself;
#   - H = 90 d at Omega = 0.0176 from its own fill (Eq. 17's H; Froude 0.028);
# and, branched from the steady bed of the seed-1 case at 0.0187 (a branched
# transient, dem_cases.branches), H = 75 d at 0.0178 and 0.0198 and the
# frictionless-end-wall case at 0.0187; and 0.0187 again, branched from the
# case at 0.0198, to set beside the two run from their fills.
# A case run from the fill turns rigidly, avalanches at about 0.17
# revolutions and relaxes over some 0.4 more: it turns 0.65 revolutions of
# transient and averages until it is steady (MSER-5 cuts less than half of
# its rotating frames) with gamma0 within 5% and theta within 1% at two
# checks in a row, at most 5 s (286 sqrt(d/g)).
# Every case runs at the advised time step (0.15 Rayleigh times), with a
# 0.75 d neighbour skin and contact lists (creep_needs_nonlocal).
# Size it first with
#   .venv/bin/python benchmarks/paper_domain.py --size --rate 1.8e6 --lam 3.8 --gamma0 0.735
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
    phases.transient: {revolutions: 0.65}
    phases.average: {until_error: {gamma0: 0.05, theta: 0.01}, max: {seconds: 5.0}}
    output.contacts: true
  groups:
    - scene: default
      label: h75
      sweep:
        drum.omega: [0.0187]    # sqrt(g/d)
    - scene: default
      label: seed2
      set:
        seed: 2
      sweep:
        drum.omega: [0.0187]
    - scene: default
      label: h90
      set:
        drum.radius: 90.0
      sweep:
        drum.omega: [0.0176]
    # Branched transients (dem_cases.branches): from the steady bed of the
    # seed-1 case at 0.0187, with 0.2 revolutions for the flow to adjust and
    # averaging until steady and within the errors, at most 3 s.
    - scene: default
      label: h75b
      branch_from: paperdomain_h75_omega0.0187
      set:
        phases.transient: {revolutions: 0.2}
        phases.average: {until_error: {gamma0: 0.05, theta: 0.01}, max: {seconds: 3.0}}
      sweep:
        drum.omega: [0.0178, 0.0198]
    - scene: default
      label: smooth
      branch_from: paperdomain_h75_omega0.0187
      set:
        drum.end_walls: frictionless
        friction.particle_end_wall: 0.0
        phases.transient: {revolutions: 0.2}
        phases.average: {until_error: {gamma0: 0.05, theta: 0.01}, max: {seconds: 3.0}}
      sweep:
        drum.omega: [0.0187]
    # Back to 0.0187 from the branch at 0.0198: set beside the two cases run
    # from their fills at that rate, it measures whether a branched case is
    # statistically equivalent to one run from the fill.
    - scene: default
      label: h75c
      branch_from: paperdomain_h75b_omega0.0198
      set:
        phases.transient: {revolutions: 0.2}
        phases.average: {until_error: {gamma0: 0.05, theta: 0.01}, max: {seconds: 3.0}}
      sweep:
        drum.omega: [0.0187]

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
