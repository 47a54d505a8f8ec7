# A border on a map the evaluation does not use (docs/evaluation/maps), written by hand.
# A scenario file plus `trials`; start_pose and seed at the top are trial 1's.
name: depot_along_the_boxes
description: "a 6.1 m x 0.8 m strip 0.3 m above a row of the depot's boxes, 0.4 m below a row of posts"
map: ../../../../src/virtual_borders/data/maps/depot.yaml
keep_off: inside
border:
- [17.2, 6.6]
- [23.3, 6.6]
- [23.3, 7.4]
- [17.2, 7.4]
start_pose: [16.2, 7.0, 0.0]
seed: 60090
time_limit_s: 300.0
trials:
- start_pose: [16.2, 7.0, 0.0]
  seed: 60090
- start_pose: [24.3, 7.0, 3.1]
  seed: 60091
- start_pose: [19.0, 8.2, -2.5]
  seed: 60092
