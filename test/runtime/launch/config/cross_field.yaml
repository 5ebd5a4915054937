# max_m below min_m: rejected at max_m.
min_m: 0.4
max_m: 0.1
