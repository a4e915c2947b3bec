# Tests of tools/.
vio_add_test(eval_cli_test LABELS unit
  SOURCES eval_cli_test.cpp
  LIBS vio::tools_eval yaml-cpp VioOpenCV::core VioOpenCV::imgcodecs)
vio_add_test(eval_datasets_test LABELS unit
  SOURCES eval_datasets_test.cpp
  LIBS vio::tools_eval yaml-cpp)
# The read-only reference data sits next to the source tree (see ../shared/data/README.md).
target_compile_definitions(eval_datasets_test PRIVATE VIO_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")
vio_add_test(eval_peer_agreement_test LABELS unit
  SOURCES eval_peer_agreement_test.cpp
  LIBS vio::tools_eval yaml-cpp)
target_compile_definitions(eval_peer_agreement_test PRIVATE VIO_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")

# vio-sim (tools/sim): motion/IMU consistency, noise statistics, rendering geometry, dataset round trip, faults.
foreach(_t sim_imu_test sim_noise_test sim_render_test sim_dataset_test sim_texture_test sim_wheel_odometry_test)
  vio_add_test(${_t} LABELS unit SOURCES ${_t}.cpp LIBS vio::tools_sim vio::drivers_replay VioOpenCV::core VioOpenCV::imgcodecs)
  target_compile_definitions(${_t} PRIVATE VIO_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")
endforeach()
target_link_libraries(sim_wheel_odometry_test PRIVATE vio::can_c)  # decodes the log as the firmware does
if(VIO_BUILD_BENCHMARKS)
  add_executable(sim_render_bench sim_render_bench.cpp)
  vio_target_defaults(sim_render_bench)
  target_link_libraries(sim_render_bench PRIVATE vio::tools_sim benchmark::benchmark)
  add_test(NAME sim_render_bench COMMAND sim_render_bench --benchmark_min_time=0.5)
  set_tests_properties(sim_render_bench PROPERTIES LABELS bench TIMEOUT 300)
endif()
# vio-sim timestamp faults (dup_ts, ooo_ts, jump_ts) read back by EurocDataset: rejected at their line, or skipped and counted.
vio_add_test(sim_timestamp_faults_test LABELS unit faults SOURCES sim_timestamp_faults_test.cpp
  LIBS vio::tools_sim vio::drivers_replay)
