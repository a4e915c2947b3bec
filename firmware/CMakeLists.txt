# firmware: wires drivers, estimator and CAN together; the vio-firmware executable.
add_subdirectory(config)
add_subdirectory(pipeline)
add_subdirectory(health)
add_subdirectory(can)
add_subdirectory(estimator)
add_subdirectory(publisher)
add_subdirectory(app)

# install() rules and CPack (.deb) of the board package: `cpack` in a build folder.
include(${CMAKE_CURRENT_SOURCE_DIR}/packaging/VioPackaging.cmake)
