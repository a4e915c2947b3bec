# vio_firmware_config: readers for calibration files (Kalibr camchain-imucam.yaml and imu.yaml, EuRoC
# sensor.yaml) into the vio::core calibration types, and the board configuration of vio-firmware
# (firmware_config.hpp; reference docs/config.md, examples in boards/). Startup-time code: allocates
# and throws freely.
add_library(vio_firmware_config
  src/config_error.cpp
  src/euroc_sensor.cpp
  src/firmware_config.cpp
  src/kalibr_camchain.cpp
  src/kalibr_imu.cpp
  src/yaml_reader.cpp)
add_library(vio::firmware_config ALIAS vio_firmware_config)
# FrontEndConfig and SmootherConfig are plain header-only structs: their include folders, not the
# targets (which would bring OpenCV into every reader of a YAML file).
target_include_directories(vio_firmware_config PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  ${PROJECT_SOURCE_DIR}/vio_core/frontend/include ${PROJECT_SOURCE_DIR}/vio_core/estimator/include)
target_link_libraries(vio_firmware_config PUBLIC vio::core_camera vio::hal Eigen3::Eigen
  PRIVATE yaml-cpp)
vio_target_defaults(vio_firmware_config)

# Fuzz targets of the readers (libFuzzer under the `fuzz` preset, corpus replay as a unit test
# otherwise); seed corpora and saved findings in tests/fuzz/corpus/<target>/.
if(VIO_BUILD_TESTS OR VIO_FUZZ)
  foreach(_fuzzer config_kalibr_camchain_fuzz config_kalibr_imu_fuzz config_euroc_sensor_fuzz)
    vio_add_fuzzer(${_fuzzer}
      SOURCES fuzz/${_fuzzer}.cpp
      LIBS vio::firmware_config vio::core_camera
      CORPUS ${PROJECT_SOURCE_DIR}/tests/fuzz/corpus/${_fuzzer})
  endforeach()
endif()
