# Evaluation map 8 of 10: a 3.6 m x 1.9 m rectangle, a large working area; perimeter 11.000 m
# (target 11 m), rectangle, convex, keep off the outside.
# Made by `vborders dataset DIR` (virtual_borders.evaluation.dataset); do not edit by hand.
# A scenario file plus `trials`; start_pose and seed at the top are trial 1's.
name: border_11m
description: a 3.6 m x 1.9 m rectangle, a large working area
map: lab
keep_off: outside
border:
  - [3.05, 0.5]
  - [4.85, 0.5]
  - [4.85, 2.4]
  - [1.25, 2.4]
  - [1.25, 0.5]
start_pose: [1.9, 1.9, -0.8854]
seed: 1101
time_limit_s: 600.0
trials:
  - {start_pose: [1.9, 1.9, -0.8854], seed: 1101}
  - {start_pose: [5.6, 1.0, 1.8545], seed: 1102}
  - {start_pose: [3.8, 3.0, -1.4793], seed: 1103}
  - {start_pose: [3.8, 1.2, -2.8022], seed: 1104}
  - {start_pose: [5.3, 2.4, -2.4045], seed: 1105}
