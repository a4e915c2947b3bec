# vio_core: the estimator and its math. Depends on rt, Eigen and OpenCV only; never includes a Linux header.
add_subdirectory(camera)
add_subdirectory(trajectory)
add_subdirectory(imu)
add_subdirectory(frontend)
add_subdirectory(estimator)

# vio::core: the whole module in one name, for code that wants all of it.
add_library(vio_core INTERFACE)
add_library(vio::core ALIAS vio_core)
target_link_libraries(vio_core INTERFACE vio::core_camera vio::core_trajectory vio::core_imu vio::core_frontend vio::core_estimator)
