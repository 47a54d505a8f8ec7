header:
  seq: 0
  stamp:
    secs: 0
    nsecs: 0
  frame_id: camera_rgb_optical_frame
height: 480
width: 640
distortion_model: plumb_bob
D: [0.0842, -0.1721, 0.0012, -0.0008, 0.0]
K: [532.4, 0.0, 318.1, 0.0, 531.7, 243.9, 0.0, 0.0, 1.0]
R: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
P: [538.9, 0.0, 317.2, 0.0, 0.0, 540.3, 244.6, 0.0, 0.0, 0.0, 1.0, 0.0]
binning_x: 0
binning_y: 0
roi:
  x_offset: 0
  y_offset: 0
  height: 0
  width: 0
  do_rectify: false
