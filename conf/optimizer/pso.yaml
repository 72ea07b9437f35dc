# Synchronous particle swarm optimization, the paper's searcher (docs/design.md §3).
# Defaults: Clerc's constriction constants; per policy form,
# conf/settings/pso_<policy>.yaml; the paper's settings: conf/tuned/<problem>_pso.yaml.
# test: w=0.7 c1=1.5 c2=1.5 evaluations=203
# test: topology=ring evaluations=203
# test: restart={"stall":3,"population_factor":2.0} evaluations=203
defaults:
  - pso_schema
  - _self_

_target_: pso_decpomdp.optimizers.pso.PSO
w: 0.7298              # inertia
c1: 1.49618            # cognitive weight, phi1 ~ U(0, c1)
c2: 1.49618            # social weight, phi2 ~ U(0, c2)
topology: global       # global (gbest) | ring (lbest)
ring_radius: 1         # neighbours on each side for the ring
init_position: 1.0     # positions start U(-a, a)
init_velocity: 0.1     # velocities start U(-a, a)
velocity_clamp: null   # clip velocity components to +-this
position_bound: null   # clip positions to +-this
restart:               # a new swarm when this one has converged (optimizers/restarts.py)
  stall: 30            # ... or after this many iterations without a better best
  converged: true      # the swarm spans < tolerance and has stopped moving
  tolerance: 0.001
  population_factor: 1.0   # swarm size multiplier at each restart (IPOP-style: 2)
  max_population: 10000
