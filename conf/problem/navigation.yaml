# Two robots on the plane get as close as they can, walls between them (docs/design.md §6).
defaults:
  - navigation_schema
  - _self_

_target_: pso_decpomdp.problems.navigation.Navigation
starts: [[5.0, 0.2], [5.0, 7.5]]   # (x, y) per agent; n >= 2 agents meet
step_lengths: [0.1, 0.12]          # distance per step, one per agent
horizon: 50                        # steps per episode
world: [0.0, 0.0, 10.0, 10.0]      # [x0, y0, x1, y1]; positions clipped into it
segments:                          # walls [x0, y0, x1, y1] (docs/design.md §6 default layout)
  - [0.0, 2.5, 7.0, 2.5]           # wall A
  - [3.0, 5.0, 10.0, 5.0]          # wall B
rectangles: []                     # solid boxes [xmin, ymin, xmax, ymax]
distance: euclidean                # euclidean (the paper's) | geodesic (around obstacles)
input_scaling: scaled              # scaled (to [-1, 1] by the world) | raw coordinates
backend: numba                     # numba (fused kernel) | numpy (readable batched)
