# A border outside the evaluation's shapes (docs/evaluation/shapes), written by hand.
# A scenario file plus `trials`; start_pose and seed at the top are trial 1's.
name: triangle_flat
description: a triangle below the desk
map: lab
keep_off: inside
border:
- [2.0, 2.4]
- [4.4, 2.3]
- [3.0, 0.9]
start_pose: [1.0, 0.6, 0.3]
seed: 9010
time_limit_s: 600.0
trials:
- start_pose: [1.0, 0.6, 0.3]
  seed: 9010
- start_pose: [5.0, 0.8, 2.6]
  seed: 9011
- start_pose: [1.2, 2.6, -0.5]
  seed: 9012
