# A border outside the evaluation's shapes (docs/evaluation/shapes), written by hand.
# A scenario file plus `trials`; start_pose and seed at the top are trial 1's.
name: u_shape
description: a U, two concave corners
map: lab
keep_off: inside
border:
- [2.0, 0.8]
- [4.6, 0.8]
- [4.6, 2.5]
- [3.9, 2.5]
- [3.9, 1.5]
- [2.7, 1.5]
- [2.7, 2.5]
- [2.0, 2.5]
start_pose: [1.0, 0.6, 0.3]
seed: 9030
time_limit_s: 600.0
trials:
- start_pose: [1.0, 0.6, 0.3]
  seed: 9030
- start_pose: [5.0, 0.8, 2.6]
  seed: 9031
- start_pose: [1.2, 2.6, -0.5]
  seed: 9032
