# A border outside the evaluation's shapes (docs/evaluation/shapes), written by hand.
# A scenario file plus `trials`; start_pose and seed at the top are trial 1's.
name: l_shape
description: an L, one concave corner
map: lab
keep_off: inside
border:
- [2.0, 0.8]
- [4.4, 0.8]
- [4.4, 1.6]
- [3.0, 1.6]
- [3.0, 2.5]
- [2.0, 2.5]
start_pose: [1.0, 0.6, 0.3]
seed: 9020
time_limit_s: 600.0
trials:
- start_pose: [1.0, 0.6, 0.3]
  seed: 9020
- start_pose: [5.0, 0.8, 2.6]
  seed: 9021
- start_pose: [1.2, 2.6, -0.5]
  seed: 9022
