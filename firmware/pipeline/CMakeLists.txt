# pipeline: the real-time threads between drivers and estimator (rings, merge by time, counters).
add_library(vio_firmware_pipeline src/sensor_pipeline.cpp)
add_library(vio::firmware_pipeline ALIAS vio_firmware_pipeline)
target_include_directories(vio_firmware_pipeline PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(vio_firmware_pipeline PUBLIC vio::hal vio::rt)
vio_target_defaults(vio_firmware_pipeline)
