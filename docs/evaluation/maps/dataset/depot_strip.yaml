# A border on a map the evaluation does not use (docs/evaluation/maps), written by hand.
# A scenario file plus `trials`; start_pose and seed at the top are trial 1's.
name: depot_strip
description: "a 4 m x 0.6 m strip in the depot"
map: ../../../../src/virtual_borders/data/maps/depot.yaml
keep_off: inside
border:
- [2.0, 9.0]
- [6.0, 9.0]
- [6.0, 9.6]
- [2.0, 9.6]
start_pose: [1.0, 8.0, 0.5]
seed: 60080
time_limit_s: 300.0
trials:
- start_pose: [1.0, 8.0, 0.5]
  seed: 60080
- start_pose: [7.0, 10.5, -2.6]
  seed: 60081
- start_pose: [4.0, 11.0, -1.5]
  seed: 60082
