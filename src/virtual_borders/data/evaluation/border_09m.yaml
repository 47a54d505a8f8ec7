# Evaluation map 6 of 10: a rectangle with chamfered corners; perimeter 9.000 m
# (target 9 m), convex polygon, convex, keep off the outside.
# Made by `vborders dataset DIR` (virtual_borders.evaluation.dataset); do not edit by hand.
# A scenario file plus `trials`; start_pose and seed at the top are trial 1's.
name: border_09m
description: a rectangle with chamfered corners
map: lab
keep_off: outside
border:
  - [3.05, 2.2872]
  - [4.2779, 2.2872]
  - [4.7244, 1.8407]
  - [4.7244, 1.0593]
  - [4.2779, 0.6128]
  - [1.8221, 0.6128]
  - [1.3756, 1.0593]
  - [1.3756, 1.8407]
  - [1.8221, 2.2872]
start_pose: [3.1, 1.1, 0.9432]
seed: 901
time_limit_s: 600.0
trials:
  - {start_pose: [3.1, 1.1, 0.9432], seed: 901}
  - {start_pose: [0.5, 2.4, -0.2413], seed: 902}
  - {start_pose: [5.6, 2.5, -3.1056], seed: 903}
  - {start_pose: [1.2, 0.5, 1.8068], seed: 904}
  - {start_pose: [4.9, 0.5, -3.0156], seed: 905}
