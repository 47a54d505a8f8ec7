# A border outside the evaluation's shapes (docs/evaluation/shapes), written by hand.
# A scenario file plus `trials`; start_pose and seed at the top are trial 1's.
name: octagon_work
description: an octagonal working area, keep off outside
map: lab
keep_off: outside
border:
- [4.4548, 2.121]
- [3.7784, 2.7163]
- [2.8216, 2.7163]
- [2.1452, 2.121]
- [2.1452, 1.279]
- [2.8216, 0.6837]
- [3.7784, 0.6837]
- [4.4548, 1.279]
start_pose: [2.3, 1.7, 0.0]
seed: 9120
time_limit_s: 600.0
trials:
- start_pose: [2.3, 1.7, 0.0]
  seed: 9120
- start_pose: [4.2, 1.4, 2.5]
  seed: 9121
- start_pose: [3.3, 2.3, -1.6]
  seed: 9122
