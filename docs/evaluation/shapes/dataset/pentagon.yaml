# A border outside the evaluation's shapes (docs/evaluation/shapes), written by hand.
# A scenario file plus `trials`; start_pose and seed at the top are trial 1's.
name: pentagon
description: a pentagon
map: lab
keep_off: inside
border:
- [3.3, 2.6]
- [2.3489, 1.9781]
- [2.7122, 0.9719]
- [3.8878, 0.9719]
- [4.2511, 1.9781]
start_pose: [1.0, 0.6, 0.3]
seed: 9080
time_limit_s: 600.0
trials:
- start_pose: [1.0, 0.6, 0.3]
  seed: 9080
- start_pose: [5.0, 0.8, 2.6]
  seed: 9081
- start_pose: [1.2, 2.6, -0.5]
  seed: 9082
