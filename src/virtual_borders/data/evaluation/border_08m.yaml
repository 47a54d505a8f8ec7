# Evaluation map 5 of 10: a T, bar 0.7 m and stem 0.9 m wide; perimeter 8.000 m
# (target 8 m), T, non-convex, keep off the inside.
# Made by `vborders dataset DIR` (virtual_borders.evaluation.dataset); do not edit by hand.
# A scenario file plus `trials`; start_pose and seed at the top are trial 1's.
name: border_08m
description: a T, bar 0.7 m and stem 0.9 m wide
map: lab
keep_off: inside
border:
  - [3.8, 2.3]
  - [5.0, 2.3]
  - [5.0, 1.6]
  - [4.25, 1.6]
  - [4.25, 0.7]
  - [3.35, 0.7]
  - [3.35, 1.6]
  - [2.6, 1.6]
  - [2.6, 2.3]
start_pose: [2.8, 0.7, 2.543]
seed: 801
time_limit_s: 600.0
trials:
  - {start_pose: [2.8, 0.7, 2.543], seed: 801}
  - {start_pose: [5.6, 2.5, -2.1244], seed: 802}
  - {start_pose: [0.8, 2.3, -0.3422], seed: 803}
  - {start_pose: [3.0, 3.0, -0.914], seed: 804}
  - {start_pose: [4.9, 0.5, 1.7196], seed: 805}
