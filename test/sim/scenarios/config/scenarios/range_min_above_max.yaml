# [min, max] the wrong way round (a check over the pair, reported at the key)
leaf_length_m: [0.9, 0.4]
