# A border outside the evaluation's shapes (docs/evaluation/shapes), written by hand.
# A scenario file plus `trials`; start_pose and seed at the top are trial 1's.
name: strip_rot
description: "a 2.6 m x 0.6 m strip turned -15\xB0"
map: lab
keep_off: inside
border:
- [1.9667, 1.7967]
- [4.4781, 1.1238]
- [4.6333, 1.7033]
- [2.1219, 2.3762]
start_pose: [1.0, 0.6, 0.3]
seed: 9060
time_limit_s: 600.0
trials:
- start_pose: [1.0, 0.6, 0.3]
  seed: 9060
- start_pose: [5.0, 0.8, 2.6]
  seed: 9061
- start_pose: [1.2, 2.6, -0.5]
  seed: 9062
