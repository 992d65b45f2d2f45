# Benchmark drum at paper scale: one case of config/paper.yaml (H = 75 d,
# W = 2.33 d, steel-like grains, particle friction tan 10 deg, Omega = 0.002),
# to measure the per-core throughput behind the cost estimate of a paper case.
drum:
  radius: 75.0
  thickness: 2.33
  fill_fraction: 0.5
  omega: 0.002
  end_walls: rotating
grains:
  diameter_m: 0.003
  density_kg_m3: 7800.0
  youngs_modulus_pa: 5.0e6
  poisson_ratio: 0.3
  restitution: 0.6
friction:
  particle_particle: 0.176
  particle_drum: 0.8
  particle_end_wall: 0.176
numerics:
  timestep_fraction: 0.06
  dump_interval: {seconds: 0.07}
phases:
  fill: {seconds: 3.0}
  transient: {seconds: 10.0}
  average: {seconds: 10.0}
seed: 1
