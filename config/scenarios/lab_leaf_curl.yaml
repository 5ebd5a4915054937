# lab_leaf_curl (paper Fig. 9, Table 1): one plant in front of a standing robot; a robot arm's gripper holds
# the tip of a leaf and turns it about the midrib and moves it along the stalk through the 13 poses of
# Table 1 (rotation -90..90 deg, translation -9..9 cm). Three groups, one leaf each.
scenario: lab_leaf_curl
first_plant_x_m: 0.0
single_plant_y_m: 0.0
stalk_tilt_max_deg: 1.0
leaf_plane_azimuth_deg: [-10.0, 10.0]   # leaves spread across the view
soil_unevenness_m: 0.0
soil_ridge_height_m: 0.0
soil_clod_density_per_m2: 0.0
soil_margin_m: 3.0                      # the lab floor
start_x_m: -1.3                          # camera ~1.1 m in front of the stalk: the lower leaves in view
curl_rotation_deg: [-90, -75, -60, -45, -30, -15, 0, 15, 30, 45, 60, 75, 90]
curl_translation_m: [-0.09, -0.075, -0.05, -0.045, -0.03, -0.015, 0.0, 0.015, 0.03, 0.045, 0.06, 0.075, 0.09]
curl_leaf_nodes: [0, 1, 2]
curl_grip_fraction: 0.45
pose_dwell_s: 1.0
sun_irradiance: 0.0
ambient: 0.9
camera_shadows: false
lighting_changes: false
truth_stride_px: 2                      # per-object truth from every 2nd pixel (a near plant: cheap)
