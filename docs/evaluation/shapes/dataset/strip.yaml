# A border outside the evaluation's shapes (docs/evaluation/shapes), written by hand.
# A scenario file plus `trials`; start_pose and seed at the top are trial 1's.
name: strip
description: a 2.8 m x 0.6 m strip
map: lab
keep_off: inside
border:
- [1.8, 1.4]
- [4.6, 1.4]
- [4.6, 2.0]
- [1.8, 2.0]
start_pose: [1.0, 0.6, 0.3]
seed: 9050
time_limit_s: 600.0
trials:
- start_pose: [1.0, 0.6, 0.3]
  seed: 9050
- start_pose: [5.0, 0.8, 2.6]
  seed: 9051
- start_pose: [1.2, 2.6, -0.5]
  seed: 9052
