# The sensor rig of the paper's prototype (48 x 45 x 42 cm tracked chassis), base_link frame (REP-103:
# x forward, y left, z up; origin on the ground under the robot's centre). A parameter file of
# cornfusion::sim::FieldSimulator; the same values are what the pipeline reads from /tf_static.
#   LiDAR (TM16) on top of the electronics cabinet; RealSense D435 below it, centred, looking forward
#   along the row and pitched down 10 deg; IMU inside the cabinet.
lidar_xyz_m: [0.10, 0.0, 0.46]
lidar_rpy_deg: [0.0, 0.0, 0.0]
camera_xyz_m: [0.20, 0.0, 0.38]
camera_rpy_deg: [0.0, 10.0, 0.0]      # roll, pitch (> 0 = looking down), yaw
imu_xyz_m: [0.0, 0.0, 0.30]
imu_rpy_deg: [0.0, 0.0, 0.0]
# D435 colour imager at 640 x 480 (the depth stream is published aligned to it)
camera_width: 640
camera_height: 480
camera_hfov_deg: 69.4
camera_vfov_deg: 42.5
