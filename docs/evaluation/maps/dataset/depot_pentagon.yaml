# A border on a map the evaluation does not use (docs/evaluation/maps), written by hand.
# A scenario file plus `trials`; start_pose and seed at the top are trial 1's.
name: depot_pentagon
description: "a pentagon between four of the depot's shelf posts"
map: ../../../../src/virtual_borders/data/maps/depot.yaml
keep_off: inside
border:
- [19.15, 8.3]
- [19.958, 8.887]
- [19.65, 9.838]
- [18.65, 9.838]
- [18.342, 8.887]
start_pose: [18.0, 7.3, 0.8]
seed: 60070
time_limit_s: 300.0
trials:
- start_pose: [18.0, 7.3, 0.8]
  seed: 60070
- start_pose: [21.0, 9.5, 3.0]
  seed: 60071
- start_pose: [19.2, 10.9, -1.6]
  seed: 60072
