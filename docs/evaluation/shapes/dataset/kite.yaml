# A border outside the evaluation's shapes (docs/evaluation/shapes), written by hand.
# A scenario file plus `trials`; start_pose and seed at the top are trial 1's.
name: kite
description: "a kite, two 72-79\xB0 tips"
map: lab
keep_off: inside
border:
- [2.2, 1.7]
- [3.3, 0.9]
- [4.6, 1.7]
- [3.3, 2.5]
start_pose: [1.0, 0.6, 0.3]
seed: 9100
time_limit_s: 600.0
trials:
- start_pose: [1.0, 0.6, 0.3]
  seed: 9100
- start_pose: [5.0, 0.8, 2.6]
  seed: 9101
- start_pose: [1.2, 2.6, -0.5]
  seed: 9102
