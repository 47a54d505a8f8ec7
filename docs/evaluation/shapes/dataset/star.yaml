# A border outside the evaluation's shapes (docs/evaluation/shapes), written by hand.
# A scenario file plus `trials`; start_pose and seed at the top are trial 1's.
name: star
description: "a five-pointed star with 41\xB0 tips"
map: lab
keep_off: inside
border:
- [3.3, 2.8]
- [3.0296, 2.0721]
- [2.2538, 2.0399]
- [2.8625, 1.5579]
- [2.6534, 0.8101]
- [3.3, 1.24]
- [3.9466, 0.8101]
- [3.7375, 1.5579]
- [4.3462, 2.0399]
- [3.5704, 2.0721]
start_pose: [1.0, 0.6, 0.3]
seed: 9150
time_limit_s: 600.0
trials:
- start_pose: [1.0, 0.6, 0.3]
  seed: 9150
- start_pose: [5.0, 0.8, 2.6]
  seed: 9151
- start_pose: [1.2, 2.6, -0.5]
  seed: 9152
