# A border outside the evaluation's shapes (docs/evaluation/shapes), written by hand.
# A scenario file plus `trials`; start_pose and seed at the top are trial 1's.
name: rect_rot30
description: "a 1.8 m x 1.0 m rectangle turned 30\xB0"
map: lab
keep_off: inside
border:
- [2.7706, 0.817]
- [4.3294, 1.717]
- [3.8294, 2.583]
- [2.2706, 1.683]
start_pose: [1.0, 0.6, 0.3]
seed: 9040
time_limit_s: 600.0
trials:
- start_pose: [1.0, 0.6, 0.3]
  seed: 9040
- start_pose: [5.0, 0.8, 2.6]
  seed: 9041
- start_pose: [1.2, 2.6, -0.5]
  seed: 9042
