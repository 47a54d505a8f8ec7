# Evaluation map 1 of 10: a 1.2 m x 0.8 m rectangle, e.g. a rug to keep off; perimeter 4.000 m
# (target 4 m), rectangle, convex, keep off the inside.
# Made by `vborders dataset DIR` (virtual_borders.evaluation.dataset); do not edit by hand.
# A scenario file plus `trials`; start_pose and seed at the top are trial 1's.
name: border_04m
description: a 1.2 m x 0.8 m rectangle, e.g. a rug to keep off
map: lab
keep_off: inside
border:
  - [3.25, 1.1]
  - [3.85, 1.1]
  - [3.85, 1.9]
  - [2.65, 1.9]
  - [2.65, 1.1]
start_pose: [4.6, 1.8, -2.6277]
seed: 401
time_limit_s: 600.0
trials:
  - {start_pose: [4.6, 1.8, -2.6277], seed: 401}
  - {start_pose: [0.5, 2.2, -0.0432], seed: 402}
  - {start_pose: [2.4, 0.5, 0.2266], seed: 403}
  - {start_pose: [2.7, 3.0, -0.3406], seed: 404}
  - {start_pose: [0.9, 0.7, 1.3361], seed: 405}
