# One folder per stage family; each is an algorithm library plus a thin component wrapper.
add_subdirectory(common)
add_subdirectory(demo)
add_subdirectory(sim)
add_subdirectory(ranging)
add_subdirectory(viz)
add_subdirectory(segmentation)
add_subdirectory(evaluation)
add_subdirectory(calibration)
