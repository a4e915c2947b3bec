# v4l2: hal::Camera on a Linux V4L2 capture device (mmap streaming, poll + DQBUF/QBUF, monotonic
# buffer timestamps moved to mid-exposure, sequence-gap drop counting, exposure/gain controls,
# reopen with back-off). The system calls go through V4l2DeviceOps so host tests can fake the
# device; the pure rules (formats, timestamps, sequence numbers, conversion, errno mapping,
# back-off) are separate units. README.md: supported hardware and what is tested how.
add_library(vio_drivers_v4l2 STATIC
  src/v4l2_format.cpp
  src/frame_timestamp.cpp
  src/sequence_tracker.cpp
  src/grey_conversion.cpp
  src/v4l2_error.cpp
  src/reopen_backoff.cpp
  src/device_path.cpp
  src/linux_v4l2_device_ops.cpp
  src/v4l2_camera.cpp)
add_library(vio::drivers_v4l2 ALIAS vio_drivers_v4l2)
target_include_directories(vio_drivers_v4l2 PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(vio_drivers_v4l2 PUBLIC vio::hal vio::rt)
vio_target_defaults(vio_drivers_v4l2)
