# sites behind the start
scenario: lab_ranging_points
start_x_m: 0.0
sites_x_m: [-1.0, -0.5]
