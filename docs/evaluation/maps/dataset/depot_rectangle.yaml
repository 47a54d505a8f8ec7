# A border on a map the evaluation does not use (docs/evaluation/maps), written by hand.
# A scenario file plus `trials`; start_pose and seed at the top are trial 1's.
name: depot_rectangle
description: "a 3 m x 2 m rectangle in the depot's open floor"
map: ../../../../src/virtual_borders/data/maps/depot.yaml
keep_off: inside
border:
- [3.0, 3.0]
- [6.0, 3.0]
- [6.0, 5.0]
- [3.0, 5.0]
start_pose: [1.5, 1.5, 0.6]
seed: 60050
time_limit_s: 300.0
trials:
- start_pose: [1.5, 1.5, 0.6]
  seed: 60050
- start_pose: [7.5, 6.5, -2.5]
  seed: 60051
- start_pose: [2.0, 6.5, -0.8]
  seed: 60052
