# Evaluation map 3 of 10: an L, arms 1.0 m and 0.7 m wide; perimeter 6.000 m
# (target 6 m), L, non-convex, keep off the inside.
# Made by `vborders dataset DIR` (virtual_borders.evaluation.dataset); do not edit by hand.
# A scenario file plus `trials`; start_pose and seed at the top are trial 1's.
name: border_06m
description: an L, arms 1.0 m and 0.7 m wide
map: lab
keep_off: inside
border:
  - [3.65, 0.95]
  - [4.55, 0.95]
  - [4.55, 1.65]
  - [3.75, 1.65]
  - [3.75, 2.15]
  - [2.75, 2.15]
  - [2.75, 0.95]
start_pose: [2.1, 0.7, -0.2514]
seed: 601
time_limit_s: 600.0
trials:
  - {start_pose: [2.1, 0.7, -0.2514], seed: 601}
  - {start_pose: [5.6, 2.5, -2.8643], seed: 602}
  - {start_pose: [3.1, 3.0, -0.8916], seed: 603}
  - {start_pose: [4.6, 0.5, -3.0363], seed: 604}
  - {start_pose: [1.1, 2.4, -1.0512], seed: 605}
