# Interop tests against independent implementations (Cyclone DDS, npm decoders).
add_subdirectory(cyclone)
add_subdirectory(npm)
