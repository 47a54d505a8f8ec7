# A border outside the evaluation's shapes (docs/evaluation/shapes), written by hand.
# A scenario file plus `trials`; start_pose and seed at the top are trial 1's.
name: trapezoid
description: a trapezoid
map: lab
keep_off: inside
border:
- [2.0, 0.9]
- [4.6, 0.9]
- [4.0, 2.2]
- [2.6, 2.2]
start_pose: [1.0, 0.6, 0.3]
seed: 9090
time_limit_s: 600.0
trials:
- start_pose: [1.0, 0.6, 0.3]
  seed: 9090
- start_pose: [5.0, 0.8, 2.6]
  seed: 9091
- start_pose: [1.2, 2.6, -0.5]
  seed: 9092
