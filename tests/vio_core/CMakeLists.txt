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
vio_add_test(imu_range_test LABELS unit SOURCES imu_range_test.cpp LIBS vio::core_imu)
vio_add_test(imu_euroc_test LABELS unit SOURCES imu_euroc_test.cpp LIBS vio::core_imu)
target_compile_definitions(imu_euroc_test PRIVATE ${VIO_IMU_TEST_DEFS})
vio_add_test(imu_static_propagator_test LABELS unit SOURCES imu_static_propagator_test.cpp
  LIBS vio::core_imu)
# Links the operator new/delete replacement: keep it in its own executable.
vio_add_test(imu_alloc_test LABELS unit SOURCES imu_alloc_test.cpp
  LIBS vio::core_imu vio::rt_alloc_guard)
# vio_core/frontend: detection, KLT, 2-point RANSAC, stereo; real EuRoC images from ../shared/data
# (skipped when absent) and vio-sim corridor images rendered in-process.
set(VIO_FRONTEND_TEST_DEFS VIO_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")
vio_add_test(frontend_euroc_test LABELS unit SOURCES frontend_euroc_test.cpp
  LIBS vio::core_frontend vio::drivers_replay vio::tools_sim VioOpenCV::imgproc)
target_compile_definitions(frontend_euroc_test PRIVATE ${VIO_FRONTEND_TEST_DEFS})
vio_add_test(frontend_sim_test LABELS unit SOURCES frontend_sim_test.cpp LIBS vio::core_frontend vio::tools_sim)
# Links the operator new/delete replacement: keep it in its own executable.
vio_add_test(frontend_alloc_test LABELS unit SOURCES frontend_alloc_test.cpp
  LIBS vio::core_frontend vio::drivers_replay vio::tools_sim vio::rt_alloc_guard)
target_compile_definitions(frontend_alloc_test PRIVATE ${VIO_FRONTEND_TEST_DEFS})
if(VIO_BUILD_BENCHMARKS)
  add_executable(frontend_bench frontend_bench.cpp)
  vio_target_defaults(frontend_bench)
  target_compile_definitions(frontend_bench PRIVATE ${VIO_FRONTEND_TEST_DEFS})
  target_link_libraries(frontend_bench PRIVATE vio::core_frontend vio::drivers_replay vio::tools_sim
    benchmark::benchmark)
  add_test(NAME frontend_bench COMMAND frontend_bench)
  set_tests_properties(frontend_bench PROPERTIES LABELS bench TIMEOUT 300 WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  add_executable(smoother_bench smoother_bench.cpp)
  vio_target_defaults(smoother_bench)
  target_link_libraries(smoother_bench PRIVATE vio::core_estimator benchmark::benchmark)
  add_test(NAME smoother_bench COMMAND smoother_bench)
  set_tests_properties(smoother_bench PROPERTIES LABELS bench TIMEOUT 300)
endif()
vio_add_test(frontend_ransac_test LABELS unit SOURCES frontend_ransac_test.cpp LIBS vio::core_frontend)
# vio_core/estimator: residual Jacobians, marginalisation, the smoother on a synthetic scenario.
vio_add_test(estimator_factors_test LABELS unit SOURCES estimator_factors_test.cpp LIBS vio::core_estimator)
# Compute-bound (7 s per case in release): the sanitizer presets run them 5-10x slower.
vio_add_test(smoother_scenario_test LABELS unit SOURCES smoother_scenario_test.cpp LIBS vio::core_estimator
  TIMEOUT 900)
# Links the operator new/delete replacement: keep it in its own executable.
vio_add_test(smoother_alloc_test LABELS unit SOURCES smoother_alloc_test.cpp
  LIBS vio::core_estimator vio::rt_alloc_guard TIMEOUT 900)
# The moving start: rotation-aided SfM, visual-inertial alignment, the initializer into the smoother.
vio_add_test(visual_inertial_init_test LABELS unit SOURCES visual_inertial_init_test.cpp
  LIBS vio::core_estimator vio::rt_alloc_guard)
vio_add_test(frontend_frozen_frame_test LABELS unit SOURCES frontend_frozen_frame_test.cpp LIBS vio::core_frontend)
# The wheel-speed factor: its buffer, and the monocular smoother on a wheeled robot with and without it.
vio_add_test(wheel_speed_buffer_test LABELS unit SOURCES wheel_speed_buffer_test.cpp LIBS vio::core_estimator)
vio_add_test(smoother_wheel_speed_test LABELS unit SOURCES smoother_wheel_speed_test.cpp LIBS vio::core_estimator
  TIMEOUT 900)
