# A border on a map the evaluation does not use (docs/evaluation/maps), written by hand.
# A scenario file plus `trials`; start_pose and seed at the top are trial 1's.
name: tb3_strip_north
description: "a 1.6 m x 0.6 m strip between tb3_sandbox's north pillars and its wall"
map: ../../../../src/virtual_borders/data/maps/tb3_sandbox.yaml
keep_off: inside
border:
- [-0.8, 1.6]
- [0.8, 1.6]
- [0.8, 2.2]
- [-0.8, 2.2]
start_pose: [0.55, 0.55, 1.5]
seed: 60040
time_limit_s: 300.0
trials:
- start_pose: [0.55, 0.55, 1.5]
  seed: 60040
- start_pose: [-1.6, 0.6, 0.6]
  seed: 60041
- start_pose: [1.6, 0.6, 2.4]
  seed: 60042
