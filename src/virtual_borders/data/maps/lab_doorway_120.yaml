image: lab_doorway_120.pgm
mode: trinary
resolution: 0.025
origin: [-0.2, -0.2, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
