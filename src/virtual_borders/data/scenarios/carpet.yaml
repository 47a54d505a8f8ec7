# The demo: teach a keep-off area around the carpet of the built-in lab (6.1 m x 3.5 m).
# The carpet spans x 2.7..4.3 m, y 1.2..2.2 m; the border runs 15 cm outside its edge.
name: carpet
map: lab
border:
  - [2.55, 1.05]
  - [4.45, 1.05]
  - [4.45, 2.35]
  - [2.55, 2.35]
keep_off: inside
start_pose: [1.2, 1.0, 0.0]
seed: 1
time_limit_s: 300
