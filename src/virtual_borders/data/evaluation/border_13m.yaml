# Evaluation map 10 of 10: a U, legs 1.4 m wide, notch 1.2 m x 0.9 m; perimeter 13.000 m
# (target 13 m), U, non-convex, keep off the outside.
# Made by `vborders dataset DIR` (virtual_borders.evaluation.dataset); do not edit by hand.
# A scenario file plus `trials`; start_pose and seed at the top are trial 1's.
name: border_13m
description: a U, legs 1.4 m wide, notch 1.2 m x 0.9 m
map: lab
keep_off: outside
border:
  - [2.95, 0.75]
  - [4.95, 0.75]
  - [4.95, 2.35]
  - [3.55, 2.35]
  - [3.55, 1.45]
  - [2.35, 1.45]
  - [2.35, 2.35]
  - [0.95, 2.35]
  - [0.95, 0.75]
start_pose: [5.5, 1.3, 2.6046]
seed: 1301
time_limit_s: 600.0
trials:
  - {start_pose: [5.5, 1.3, 2.6046], seed: 1301}
  - {start_pose: [0.5, 2.4, -0.2352], seed: 1302}
  - {start_pose: [3.3, 3.0, -0.4358], seed: 1303}
  - {start_pose: [2.0, 1.2, 1.0807], seed: 1304}
  - {start_pose: [3.9, 1.2, 2.9126], seed: 1305}
