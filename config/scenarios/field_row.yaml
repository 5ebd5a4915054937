# field_row (paper section 3.4, Fig. 21): a row section between two rows 60 cm apart; the robot stops at
# 10 measurement sites 40 cm apart. Plants are numbered along the inter-row (the left and right plant at one
# position get consecutive ids), so at site k the ~8 plants ahead in view beyond 30 cm are 2k-1 .. 2k+6
# (site 1: plants 1-8, site 2: plants 3-10). Sheathed leaves split the visible stalks into segments.
scenario: field_row
rows_per_side: 1
plants_per_row: 16
row_spacing_m: 0.6
plant_spacing_m: 0.4
first_plant_x_m: 0.0
sheath_fraction: [0.3, 0.6]
speed_mps: 0.1
start_x_m: -1.0
sites: 10
first_site_x_m: -0.65        # camera (0.2 m ahead of base_link) ~0.45 m behind the first plant pair
site_spacing_m: 0.4
site_dwell_s: 2.0
