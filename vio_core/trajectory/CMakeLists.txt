# vio_core_trajectory: trajectory formats (TUM, EuRoC, KITTI), association, Umeyama alignment, ATE/RPE.
# std + Eigen only; used by tools/eval and by tests that judge the estimator's accuracy.
add_library(vio_core_trajectory
  src/trajectory_io.cpp
  src/association.cpp
  src/alignment.cpp
  src/trajectory_metrics.cpp)
add_library(vio::core_trajectory ALIAS vio_core_trajectory)
target_include_directories(vio_core_trajectory PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(vio_core_trajectory PUBLIC Eigen3::Eigen)
vio_target_defaults(vio_core_trajectory)
