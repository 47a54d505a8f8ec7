# A border on a map the evaluation does not use (docs/evaluation/maps), written by hand.
# A scenario file plus `trials`; start_pose and seed at the top are trial 1's.
name: tb3_triangle
description: "a triangle round tb3_sandbox's east pillar, 0.25 m from the pillars beside it and its tip 0.35 m from the arena's wall"
map: ../../../../src/virtual_borders/data/maps/tb3_sandbox.yaml
keep_off: inside
border:
- [0.55, -0.9]
- [2.1, 0.0]
- [0.55, 0.9]
start_pose: [-0.55, -0.55, 0.0]
seed: 60010
time_limit_s: 300.0
trials:
- start_pose: [-0.55, -0.55, 0.0]
  seed: 60010
- start_pose: [0.55, -1.75, 1.2]
  seed: 60011
- start_pose: [-0.55, 0.55, -0.3]
  seed: 60012
