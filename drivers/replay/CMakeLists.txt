# replay: EuRoC/ASL dataset reader and writer, and hal::Camera / hal::Imu replay drivers over it, so a
# bench replay runs the same threads and code as the board.
add_library(vio_drivers_replay
  src/euroc_csv.cpp
  src/euroc_sensor_yaml.cpp
  src/euroc_dataset.cpp
  src/euroc_writer.cpp
  src/replay_clock.cpp
  src/replay_imu.cpp
  src/replay_camera.cpp)
add_library(vio::drivers_replay ALIAS vio_drivers_replay)
target_include_directories(vio_drivers_replay PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(vio_drivers_replay
  PUBLIC vio::hal vio::rt VioOpenCV::core
  PRIVATE VioOpenCV::imgcodecs yaml-cpp Threads::Threads)
vio_target_defaults(vio_drivers_replay)
