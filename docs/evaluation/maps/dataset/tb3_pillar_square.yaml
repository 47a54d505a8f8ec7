# A border on a map the evaluation does not use (docs/evaluation/maps), written by hand.
# A scenario file plus `trials`; start_pose and seed at the top are trial 1's.
name: tb3_pillar_square
description: "a 1.2 m square round tb3_sandbox's central pillar (0.3 m from it)"
map: ../../../../src/virtual_borders/data/maps/tb3_sandbox.yaml
keep_off: inside
border:
- [-0.6, -0.6]
- [0.6, -0.6]
- [0.6, 0.6]
- [-0.6, 0.6]
start_pose: [-1.6, -0.5, 0.3]
seed: 60000
time_limit_s: 300.0
trials:
- start_pose: [-1.6, -0.5, 0.3]
  seed: 60000
- start_pose: [0.55, -1.75, 1.8]
  seed: 60001
- start_pose: [-0.55, 1.7, -1.2]
  seed: 60002
