# A border outside the evaluation's shapes (docs/evaluation/shapes), written by hand.
# A scenario file plus `trials`; start_pose and seed at the top are trial 1's.
name: triangle
description: "a triangle with a 58\xB0 tip"
map: lab
keep_off: inside
border:
- [2.2, 0.9]
- [4.6, 1.0]
- [3.3, 2.5]
start_pose: [1.0, 0.6, 0.3]
seed: 9000
time_limit_s: 600.0
trials:
- start_pose: [1.0, 0.6, 0.3]
  seed: 9000
- start_pose: [5.0, 0.8, 2.6]
  seed: 9001
- start_pose: [1.2, 2.6, -0.5]
  seed: 9002
