# Evaluation map 2 of 10: a pentagon, a small working area; perimeter 5.000 m
# (target 5 m), convex polygon, convex, keep off the outside.
# Made by `vborders dataset DIR` (virtual_borders.evaluation.dataset); do not edit by hand.
# A scenario file plus `trials`; start_pose and seed at the top are trial 1's.
name: border_05m
description: a pentagon, a small working area
map: lab
keep_off: outside
border:
  - [3.35, 1.1146]
  - [2.6007, 1.1146]
  - [2.4134, 1.7702]
  - [3.35, 2.2854]
  - [4.2866, 1.7702]
  - [4.0993, 1.1146]
start_pose: [4.6, 0.6, 2.7992]
seed: 501
time_limit_s: 600.0
trials:
  - {start_pose: [4.6, 0.6, 2.7992], seed: 501}
  - {start_pose: [0.6, 2.3, -1.0799], seed: 502}
  - {start_pose: [3.3, 3.0, -1.9107], seed: 503}
  - {start_pose: [2.2, 0.5, 0.2033], seed: 504}
  - {start_pose: [5.6, 2.5, -2.111], seed: 505}
