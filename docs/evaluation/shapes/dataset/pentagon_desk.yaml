# A border outside the evaluation's shapes (docs/evaluation/shapes), written by hand.
# A scenario file plus `trials`; start_pose and seed at the top are trial 1's.
name: pentagon_desk
description: a pentagon 0.15 m from the desk
map: lab
keep_off: inside
border:
- [1.6, 2.75]
- [1.0769, 2.37]
- [1.2767, 1.755]
- [1.9233, 1.755]
- [2.1231, 2.37]
start_pose: [3.0, 1.2, 2.5]
seed: 9180
time_limit_s: 600.0
trials:
- start_pose: [3.0, 1.2, 2.5]
  seed: 9180
- start_pose: [2.8, 2.4, 3.1]
  seed: 9181
- start_pose: [1.2, 1.0, 1.2]
  seed: 9182
