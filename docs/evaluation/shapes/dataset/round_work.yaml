# A border outside the evaluation's shapes (docs/evaluation/shapes), written by hand.
# A scenario file plus `trials`; start_pose and seed at the top are trial 1's.
name: round_work
description: a round working area, 2.2 m across, keep off outside
map: lab
keep_off: outside
border:
- [4.4, 1.7]
- [4.3789, 1.9146]
- [4.3163, 2.121]
- [4.2146, 2.3111]
- [4.0778, 2.4778]
- [3.9111, 2.6146]
- [3.721, 2.7163]
- [3.5146, 2.7789]
- [3.3, 2.8]
- [3.0854, 2.7789]
- [2.879, 2.7163]
- [2.6889, 2.6146]
- [2.5222, 2.4778]
- [2.3854, 2.3111]
- [2.2837, 2.121]
- [2.2211, 1.9146]
- [2.2, 1.7]
- [2.2211, 1.4854]
- [2.2837, 1.279]
- [2.3854, 1.0889]
- [2.5222, 0.9222]
- [2.6889, 0.7854]
- [2.879, 0.6837]
- [3.0854, 0.6211]
- [3.3, 0.6]
- [3.5146, 0.6211]
- [3.721, 0.6837]
- [3.9111, 0.7854]
- [4.0778, 0.9222]
- [4.2146, 1.0889]
- [4.3163, 1.279]
- [4.3789, 1.4854]
start_pose: [2.3, 1.7, 0.0]
seed: 9170
time_limit_s: 600.0
trials:
- start_pose: [2.3, 1.7, 0.0]
  seed: 9170
- start_pose: [4.2, 1.4, 2.5]
  seed: 9171
- start_pose: [3.3, 2.3, -1.6]
  seed: 9172
