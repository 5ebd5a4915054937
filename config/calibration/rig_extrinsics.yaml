# The sensor rig of config/rig.yaml as frame pairs (base_link: x forward, y left, z up), the transforms the
# simulator publishes on /tf_static. translation: the child's origin in the parent frame [m]; rotation: unit
# quaternion [x, y, z, w] (parent <- child). Checked against the simulator's rig by test/calibration.
transforms:
  - parent: base_link
    child: lidar_link
    translation: [0.10, 0.0, 0.46]
    rotation: [0, 0, 0, 1]
  - parent: base_link
    child: camera_color_optical_frame          # the D435 colour imager, pitched 10 deg down, 1.5 cm left of camera_link
    translation: [0.20, 0.015, 0.38]
    rotation: [0.54167522041970184, -0.54167522041970184, 0.45451947767204365, -0.45451947767204365]
  - parent: base_link
    child: imu_link
    translation: [0.0, 0.0, 0.30]
    rotation: [0, 0, 0, 1]
