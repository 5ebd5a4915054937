# a negative plant spacing
scenario: drive
plant_spacing_m: -0.4
