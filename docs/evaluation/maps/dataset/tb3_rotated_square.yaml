# A border on a map the evaluation does not use (docs/evaluation/maps), written by hand.
# A scenario file plus `trials`; start_pose and seed at the top are trial 1's.
name: tb3_rotated_square
description: "a 1.1 m square turned 15 deg round tb3_sandbox's south pillar, 0.3 m from it and its neighbours"
map: ../../../../src/virtual_borders/data/maps/tb3_sandbox.yaml
keep_off: inside
border:
- [-0.389, -1.774]
- [0.674, -1.489]
- [0.389, -0.426]
- [-0.674, -0.711]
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
