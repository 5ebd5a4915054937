# Benchmarks (not tests): build with 'make bench'.
add_custom_target(benchmarks)
