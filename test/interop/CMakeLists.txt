# Interop tests against independent implementations (Cyclone DDS, npm decoders).
