# firmware: wires drivers, estimator and CAN together; the vio-firmware executable.
add_subdirectory(config)
add_subdirectory(pipeline)
add_subdirectory(can)
add_subdirectory(estimator)
add_subdirectory(publisher)
add_subdirectory(app)
