# Evaluation map 9 of 10: a large L, arms 1.6 m and 1.0 m wide; perimeter 12.000 m
# (target 12 m), L, non-convex, keep off the inside.
# Made by `vborders dataset DIR` (virtual_borders.evaluation.dataset); do not edit by hand.
# A scenario file plus `trials`; start_pose and seed at the top are trial 1's.
name: border_12m
description: a large L, arms 1.6 m and 1.0 m wide
map: lab
keep_off: inside
border:
  - [2.95, 0.45]
  - [0.95, 0.45]
  - [0.95, 2.45]
  - [2.55, 2.45]
  - [2.55, 1.45]
  - [4.95, 1.45]
  - [4.95, 0.45]
start_pose: [4.0, 0.9, 2.5705]
seed: 1201
time_limit_s: 600.0
trials:
  - {start_pose: [4.0, 0.9, 2.5705], seed: 1201}
  - {start_pose: [1.4, 2.0, -1.7929], seed: 1202}
  - {start_pose: [3.4, 3.0, -2.2171], seed: 1203}
  - {start_pose: [5.3, 2.3, 2.962], seed: 1204}
  - {start_pose: [5.6, 1.0, 2.137], seed: 1205}
