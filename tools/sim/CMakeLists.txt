# sim: vio-sim, photometric visual-inertial simulator writing EuRoC datasets with exact ground truth.
# Host tool: may use drivers/replay's EurocWriter. See README.md for the model and the CLI.
add_library(vio_tools_sim
  src/se3_spline.cpp
  src/imu_synthesis.cpp
  src/motion_profile.cpp
  src/procedural_texture.cpp
  src/scene.cpp
  src/camera_renderer.cpp
  src/fault_spec.cpp
  src/simulation_config.cpp
  src/simulator.cpp
  src/wheel_odometry.cpp)
add_library(vio::tools_sim ALIAS vio_tools_sim)
target_include_directories(vio_tools_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(vio_tools_sim
  PUBLIC vio::core_camera vio::core_trajectory vio::drivers_replay Eigen3::Eigen VioOpenCV::core
  PRIVATE yaml-cpp VioOpenCV::imgcodecs VioOpenCV::imgproc vio::can_c)
vio_target_defaults(vio_tools_sim)

add_executable(vio-sim src/main.cpp)
target_link_libraries(vio-sim PRIVATE vio::tools_sim)
vio_target_defaults(vio-sim)
