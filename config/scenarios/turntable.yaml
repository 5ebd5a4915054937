# turntable (paper section 3.3, Fig. 19): a corn model on a turntable in front of a standing robot, turned in
# 72 steps of 5 deg. Its leaf sheaths hide parts of the stalk, so the camera sees the stalk in segments.
scenario: turntable
first_plant_x_m: 0.0
single_plant_y_m: 0.0
stalk_height_m: [0.9, 0.9]
stalk_tilt_max_deg: 3.0
internode_length_m: [0.25, 0.30]        # about three nodes in view, so three visible stalk segments
sheath_fraction: [0.35, 0.45]
soil_unevenness_m: 0.0
soil_ridge_height_m: 0.0
soil_clod_density_per_m2: 0.0
soil_margin_m: 3.0                      # the lab floor
start_x_m: -1.0
turntable_step_deg: 5.0
turntable_steps: 72
pose_dwell_s: 0.5
sun_irradiance: 0.0
ambient: 0.9
camera_shadows: false
lighting_changes: false
truth_stride_px: 2                      # per-object truth from every 2nd pixel (a near plant: cheap)
