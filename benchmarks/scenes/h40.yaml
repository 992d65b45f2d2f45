# Benchmark drum: the default drum at twice the radius (H = 40 d, about 5700
# grains), to see where a second MPI rank pays.
drum:
  radius: 40.0            # H (d)
  thickness: 2.33         # W (d), gap between the end walls
  fill_fraction: 0.5
  omega: 0.025            # sqrt(g/d)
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
  dump_interval: {seconds: 0.035}   # 2 sqrt(d/g)
phases:
  fill: {seconds: 1.6}
  transient: {seconds: 1.6}
  average: {seconds: 2.6}
seed: 1
