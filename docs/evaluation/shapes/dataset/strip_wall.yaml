# A border outside the evaluation's shapes (docs/evaluation/shapes), written by hand.
# A scenario file plus `trials`; start_pose and seed at the top are trial 1's.
name: strip_wall
description: a 3.5 m x 0.5 m strip 0.3 m from a wall
map: lab
keep_off: inside
border:
- [1.0, 0.3]
- [4.5, 0.3]
- [4.5, 0.8]
- [1.0, 0.8]
start_pose: [2.0, 1.8, -0.5]
seed: 9190
time_limit_s: 600.0
trials:
- start_pose: [2.0, 1.8, -0.5]
  seed: 9190
- start_pose: [5.0, 1.5, 3.0]
  seed: 9191
- start_pose: [3.0, 2.5, -1.2]
  seed: 9192
