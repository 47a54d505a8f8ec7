# A border on a map the evaluation does not use (docs/evaluation/maps), written by hand.
# A scenario file plus `trials`; start_pose and seed at the top are trial 1's.
name: tb3_working_area
description: "a 3.2 m x 1.1 m working area across tb3_sandbox's middle row of pillars"
map: ../../../../src/virtual_borders/data/maps/tb3_sandbox.yaml
keep_off: outside
border:
- [-1.6, -0.55]
- [1.6, -0.55]
- [1.6, 0.55]
- [-1.6, 0.55]
start_pose: [-0.55, 0.0, 0.0]
seed: 60020
time_limit_s: 300.0
trials:
- start_pose: [-0.55, 0.0, 0.0]
  seed: 60020
- start_pose: [0.55, 0.3, 3.0]
  seed: 60021
- start_pose: [0.55, -0.35, -1.5]
  seed: 60022
