# Tests of vio_core/.
vio_add_test(camera_model_test LABELS unit
  SOURCES camera_model_test.cpp
  LIBS vio::core_camera VioOpenCV::core VioOpenCV::calib3d)
vio_add_test(trajectory_io_test LABELS unit
  SOURCES trajectory_io_test.cpp
  LIBS vio::core_trajectory)
vio_add_test(trajectory_alignment_test LABELS unit
  SOURCES trajectory_alignment_test.cpp
  LIBS vio::core_trajectory)
vio_add_test(trajectory_metrics_test LABELS unit
  SOURCES trajectory_metrics_test.cpp
  LIBS vio::core_trajectory)
# vio_core/imu: SO(3), preintegration, propagation, static initialisation; real EuRoC data from
# ../shared/data beside the source tree (skipped when absent).
set(VIO_IMU_TEST_DEFS VIO_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")
vio_add_test(imu_so3_test LABELS unit SOURCES imu_so3_test.cpp LIBS vio::core_imu)
vio_add_test(imu_preintegrator_test LABELS unit SOURCES imu_preintegrator_test.cpp LIBS vio::core_imu)
vio_add_test(imu_euroc_test LABELS unit SOURCES imu_euroc_test.cpp LIBS vio::core_imu)
target_compile_definitions(imu_euroc_test PRIVATE ${VIO_IMU_TEST_DEFS})
vio_add_test(imu_static_propagator_test LABELS unit SOURCES imu_static_propagator_test.cpp
  LIBS vio::core_imu)
# Links the operator new/delete replacement: keep it in its own executable.
vio_add_test(imu_alloc_test LABELS unit SOURCES imu_alloc_test.cpp
  LIBS vio::core_imu vio::rt_alloc_guard)
