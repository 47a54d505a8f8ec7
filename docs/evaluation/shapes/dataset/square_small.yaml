# A border outside the evaluation's shapes (docs/evaluation/shapes), written by hand.
# A scenario file plus `trials`; start_pose and seed at the top are trial 1's.
name: square_small
description: "a 0.8 m square (0.64 m\xB2)"
map: lab
keep_off: inside
border:
- [3.0, 1.4]
- [3.8, 1.4]
- [3.8, 2.2]
- [3.0, 2.2]
start_pose: [1.0, 0.6, 0.3]
seed: 9110
time_limit_s: 600.0
trials:
- start_pose: [1.0, 0.6, 0.3]
  seed: 9110
- start_pose: [5.0, 0.8, 2.6]
  seed: 9111
- start_pose: [1.2, 2.6, -0.5]
  seed: 9112
