# Smoke drum for CI and laptops: about 360 grains, a minute of LIGGGHTS.
# Too small to trust the creep decay length (the linear layer is ~2 d);
# it checks that the pipeline runs and that the wall drives the bed.
drum:
  radius: 10.0            # H (d)
  thickness: 2.33         # W (d), gap between the end walls
  fill_fraction: 0.5
  omega: 0.03             # sqrt(g/d)
  end_walls: rotating     # rotating | frictionless | periodic
grains:
  diameter_m: 0.003
  density_kg_m3: 7800.0
  youngs_modulus_pa: 5.0e6
  poisson_ratio: 0.3
  restitution: 0.6
friction:
  particle_particle: 0.4
  particle_drum: 0.8
  particle_end_wall: 0.3
numerics:
  timestep_fraction: 0.06    # of the Rayleigh time
  dump_interval: {seconds: 0.05}
phases:
  fill: {seconds: 0.8}
  transient: {seconds: 1.0}
  average: {seconds: 0.8}
seed: 1
