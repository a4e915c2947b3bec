# firmware: wires drivers, estimator and CAN together; the vio-firmware executable.
add_subdirectory(config)
add_subdirectory(pipeline)
add_subdirectory(app)
add_subdirectory(can)
