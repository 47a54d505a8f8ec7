# Evaluation map 7 of 10: a rectangle with a 1.0 m x 0.4 m notch; perimeter 10.000 m
# (target 10 m), notched rectangle, non-convex, keep off the inside.
# Made by `vborders dataset DIR` (virtual_borders.evaluation.dataset); do not edit by hand.
# A scenario file plus `trials`; start_pose and seed at the top are trial 1's.
name: border_10m
description: a rectangle with a 1.0 m x 0.4 m notch
map: lab
keep_off: inside
border:
  - [3.05, 0.65]
  - [4.55, 0.65]
  - [4.55, 2.25]
  - [3.55, 2.25]
  - [3.55, 1.85]
  - [2.55, 1.85]
  - [2.55, 2.25]
  - [1.55, 2.25]
  - [1.55, 0.65]
start_pose: [5.2, 1.9, 2.7499]
seed: 1001
time_limit_s: 600.0
trials:
  - {start_pose: [5.2, 1.9, 2.7499], seed: 1001}
  - {start_pose: [0.5, 2.2, -0.5059], seed: 1002}
  - {start_pose: [2.9, 3.0, -0.9132], seed: 1003}
  - {start_pose: [2.1, 1.1, 0.6313], seed: 1004}
  - {start_pose: [3.8, 1.4, -2.5902], seed: 1005}
