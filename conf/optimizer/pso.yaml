# Synchronous PSO (docs/design.md §3). Defaults are the paper's navigation setting.
# test: w=0.7 c1=1.5 c2=1.5 evaluations=203
# test: topology=ring evaluations=203
defaults:
  - pso_schema
  - _self_

_target_: pso_decpomdp.optimizers.pso.PSO
w: 0.4                 # inertia
c1: 0.8                # cognitive weight, phi1 ~ U(0, c1)
c2: 0.6                # social weight, phi2 ~ U(0, c2)
topology: global       # global (gbest) | ring (lbest)
ring_radius: 1         # neighbours on each side for the ring
init_position: 1.0     # positions start U(-a, a)
init_velocity: 0.1     # velocities start U(-a, a)
velocity_clamp: null   # clip velocity components to +-this
position_bound: null   # clip positions to +-this
