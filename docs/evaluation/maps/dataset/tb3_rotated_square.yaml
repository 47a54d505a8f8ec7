# A border on a map the evaluation does not use (docs/evaluation/maps), written by hand.
# A scenario file plus `trials`; start_pose and seed at the top are trial 1's.
name: tb3_rotated_square
description: "a 1 m square turned 30 deg round tb3_sandbox's south pillar"
map: ../../../../src/virtual_borders/data/maps/tb3_sandbox.yaml
keep_off: inside
border:
- [-0.183, -1.783]
- [0.683, -1.283]
- [0.183, -0.417]
- [-0.683, -0.917]
start_pose: [0.55, -0.3, -2.0]
seed: 60030
time_limit_s: 300.0
trials:
- start_pose: [0.55, -0.3, -2.0]
  seed: 60030
- start_pose: [-1.7, -0.5, -0.8]
  seed: 60031
- start_pose: [0.9, -2.1, 2.6]
  seed: 60032
