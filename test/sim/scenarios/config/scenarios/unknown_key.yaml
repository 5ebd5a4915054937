# a key the simulator does not have
scenario: drive
plant_spacing: 0.4
