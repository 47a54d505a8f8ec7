# Evaluation map 4 of 10: a hexagon; perimeter 7.000 m
# (target 7 m), convex polygon, convex, keep off the outside.
# Made by `vborders dataset DIR` (virtual_borders.evaluation.dataset); do not edit by hand.
# A scenario file plus `trials`; start_pose and seed at the top are trial 1's.
name: border_07m
description: a hexagon
map: lab
keep_off: outside
border:
  - [3.35, 0.6804]
  - [4.115, 0.6804]
  - [4.6614, 1.5]
  - [4.115, 2.3196]
  - [2.585, 2.3196]
  - [2.0386, 1.5]
  - [2.585, 0.6804]
start_pose: [5.5, 1.7, 2.7211]
seed: 701
time_limit_s: 600.0
trials:
  - {start_pose: [5.5, 1.7, 2.7211], seed: 701}
  - {start_pose: [0.9, 0.5, 1.2471], seed: 702}
  - {start_pose: [2.7, 3.0, -0.2884], seed: 703}
  - {start_pose: [0.9, 2.4, -0.7127], seed: 704}
  - {start_pose: [3.8, 1.6, -2.6447], seed: 705}
