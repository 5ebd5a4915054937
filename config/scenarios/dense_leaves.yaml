# dense_leaves: plants 20 cm apart with long, wide leaves along the row, so the leaves of neighbouring plants
# overlap in the camera's view (the overlap check of paper section 3.1).
scenario: dense_leaves
rows_per_side: 1
plants_per_row: 30
plant_spacing_m: 0.2
plant_jitter_along_m: 0.02
leaf_length_m: [0.7, 1.0]
leaf_max_width_m: [0.08, 0.11]
leaf_plane_azimuth_deg: [30.0, 60.0]     # leaves reach diagonally towards the neighbours
speed_mps: 0.1
start_x_m: -1.0
