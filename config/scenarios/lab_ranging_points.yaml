# lab_ranging_points (paper Fig. 15, Tables 2-3): one corn model 30 cm beside the robot's line on a flat lab
# floor; the robot drives towards it at 0.1 m/s and stops at four measurement points 40 cm apart, looking
# forward past the plant. Numbered as the paper: point 1 is nearest (visited last).
scenario: lab_ranging_points
first_plant_x_m: 0.0
single_plant_y_m: 0.30
stalk_tilt_max_deg: 2.0
soil_unevenness_m: 0.0
soil_ridge_height_m: 0.0
soil_clod_density_per_m2: 0.0
soil_margin_m: 3.0                      # the lab floor
wobble_roll_deg: 0.1
wobble_pitch_deg: 0.1
wobble_yaw_deg: 0.05
wobble_heave_m: 0.0
speed_mps: 0.1
start_x_m: -2.2
sites_x_m: [-1.6, -1.2, -0.8, -0.4]       # camera (0.2 m ahead of base_link) 1.4 / 1.0 / 0.6 / 0.2 m behind the stalk
site_ids: [4, 3, 2, 1]
site_dwell_s: 2.0
# indoors: no sun, even room light
sun_irradiance: 0.0
ambient: 0.9
camera_shadows: false
lighting_changes: false
truth_stride_px: 2                      # per-object truth from every 2nd pixel (a near plant: cheap)
