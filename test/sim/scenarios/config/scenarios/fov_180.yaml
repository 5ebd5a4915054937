# a field of view of 180 deg (a pinhole cannot)
camera_hfov_deg: 180
