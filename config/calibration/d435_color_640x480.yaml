# The simulated RealSense D435 colour imager at 640 x 480 (69.4 deg x 42.5 deg, config/rig.yaml), as a ROS
# camera_info YAML (camera_calibration_parsers layout: what camera_calibration writes and camera_info_manager
# reads). Checked against the simulator's camera by test/calibration (test_calibration).
image_width: 640
image_height: 480
camera_name: d435_color
camera_matrix:
  rows: 3
  cols: 3
  data: [462.13868987296451, 0, 319.5, 0, 617.1589761579678, 239.5, 0, 0, 1]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [0, 0, 0, 0, 0]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]
projection_matrix:
  rows: 3
  cols: 4
  data: [462.13868987296451, 0, 319.5, 0, 0, 617.1589761579678, 239.5, 0, 0, 0, 1, 0]
