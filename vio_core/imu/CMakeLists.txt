# vio_core_imu: SO(3) maps, on-manifold IMU preintegration (Forster et al. 2017), IMU-rate state
# propagation and static initialisation. Eigen + vio::rt only; no Linux headers. ImuNoise comes from
# vio::core_camera's calibration types (header only there), so that is linked for its include path.
add_library(vio_core_imu
  src/so3.cpp
  src/imu_preintegrator.cpp
  src/imu_propagator.cpp
  src/static_initializer.cpp
  src/tilt.cpp)
add_library(vio::core_imu ALIAS vio_core_imu)
target_include_directories(vio_core_imu PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(vio_core_imu PUBLIC Eigen3::Eigen vio::rt vio::core_camera)
vio_target_defaults(vio_core_imu)
