# vio_core: the estimator and its math. Depends on rt, Eigen and OpenCV only; never includes a Linux header.
add_subdirectory(camera)
add_subdirectory(trajectory)
add_subdirectory(imu)
add_subdirectory(frontend)
