# A border on a map the evaluation does not use (docs/evaluation/maps), written by hand.
# A scenario file plus `trials`; start_pose and seed at the top are trial 1's.
name: depot_pentagon
description: "a pentagon by the depot's shelves"
map: ../../../../src/virtual_borders/data/maps/depot.yaml
keep_off: inside
border:
- [20.0, 7.5]
- [21.0, 8.2]
- [20.6, 9.3]
- [19.4, 9.3]
- [19.0, 8.2]
start_pose: [17.5, 7.2, 0.3]
seed: 60070
time_limit_s: 300.0
trials:
- start_pose: [17.5, 7.2, 0.3]
  seed: 60070
- start_pose: [22.5, 9.5, -2.8]
  seed: 60071
- start_pose: [20.0, 10.6, -1.5]
  seed: 60072
