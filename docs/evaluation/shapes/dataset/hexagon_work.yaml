# A border outside the evaluation's shapes (docs/evaluation/shapes), written by hand.
# A scenario file plus `trials`; start_pose and seed at the top are trial 1's.
name: hexagon_work
description: a hexagonal working area, keep off outside
map: lab
keep_off: outside
border:
- [4.6, 1.7]
- [3.95, 2.6093]
- [2.65, 2.6093]
- [2.0, 1.7]
- [2.65, 0.7907]
- [3.95, 0.7907]
start_pose: [2.3, 1.7, 0.0]
seed: 9130
time_limit_s: 600.0
trials:
- start_pose: [2.3, 1.7, 0.0]
  seed: 9130
- start_pose: [4.2, 1.4, 2.5]
  seed: 9131
- start_pose: [3.3, 2.3, -1.6]
  seed: 9132
