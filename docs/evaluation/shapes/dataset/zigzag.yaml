# A border outside the evaluation's shapes (docs/evaluation/shapes), written by hand.
# A scenario file plus `trials`; start_pose and seed at the top are trial 1's.
name: zigzag
description: "a rectangle with a zigzag edge, 44\xB0 teeth"
map: lab
keep_off: inside
border:
- [2.0, 1.0]
- [4.6, 1.0]
- [4.6, 2.4]
- [4.2, 1.9]
- [3.8, 2.4]
- [3.4, 1.9]
- [3.0, 2.4]
- [2.6, 1.9]
- [2.0, 2.4]
start_pose: [1.0, 0.6, 0.3]
seed: 9160
time_limit_s: 600.0
trials:
- start_pose: [1.0, 0.6, 0.3]
  seed: 9160
- start_pose: [5.0, 0.8, 2.6]
  seed: 9161
- start_pose: [1.2, 2.6, -0.5]
  seed: 9162
