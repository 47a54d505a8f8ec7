# A border outside the evaluation's shapes (docs/evaluation/shapes), written by hand.
# A scenario file plus `trials`; start_pose and seed at the top are trial 1's.
name: c_shape
description: a C, arms 0.6 m wide round a 0.6 m gap
map: lab
keep_off: inside
border:
- [2.0, 0.8]
- [4.4, 0.8]
- [4.4, 1.4]
- [2.8, 1.4]
- [2.8, 2.0]
- [4.4, 2.0]
- [4.4, 2.6]
- [2.0, 2.6]
start_pose: [1.0, 0.6, 0.3]
seed: 9140
time_limit_s: 600.0
trials:
- start_pose: [1.0, 0.6, 0.3]
  seed: 9140
- start_pose: [5.0, 0.8, 2.6]
  seed: 9141
- start_pose: [1.2, 2.6, -0.5]
  seed: 9142
