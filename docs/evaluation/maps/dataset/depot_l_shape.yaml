# A border on a map the evaluation does not use (docs/evaluation/maps), written by hand.
# A scenario file plus `trials`; start_pose and seed at the top are trial 1's.
name: depot_l_shape
description: "an L shape in the depot's open floor"
map: ../../../../src/virtual_borders/data/maps/depot.yaml
keep_off: inside
border:
- [8.5, 7.0]
- [11.0, 7.0]
- [11.0, 8.0]
- [9.5, 8.0]
- [9.5, 9.5]
- [8.5, 9.5]
start_pose: [7.0, 6.0, 0.5]
seed: 60060
time_limit_s: 300.0
trials:
- start_pose: [7.0, 6.0, 0.5]
  seed: 60060
- start_pose: [12.5, 8.0, 3.0]
  seed: 60061
- start_pose: [10.5, 10.5, -2.0]
  seed: 60062
