# drive: the robot drives the inter-row of a young-to-mid-season field at 0.1 m/s, no stops.
# The default input of `make run`.
scenario: drive
rows_per_side: 2
plants_per_row: 25
speed_mps: 0.1
start_x_m: -0.3
