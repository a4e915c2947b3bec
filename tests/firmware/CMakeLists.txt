# Tests of firmware/.
vio_add_test(config_reader_test LABELS unit
  SOURCES config_reader_test.cpp
  LIBS vio::firmware_config vio::core_camera)
target_compile_definitions(config_reader_test PRIVATE
  VIO_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data"
  VIO_CONFIG_FIXTURE_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
  VIO_FUZZ_CORPUS_DIR="${PROJECT_SOURCE_DIR}/tests/fuzz/corpus")

vio_add_test(sensor_pipeline_test LABELS unit SOURCES sensor_pipeline_test.cpp
  LIBS vio::firmware_pipeline vio::drivers_fake vio::rt_alloc_guard TIMEOUT 120)
vio_add_test(cli_options_test LABELS unit SOURCES cli_options_test.cpp LIBS vio::firmware_app)

# CAN pose protocol (firmware/can): DBC <-> codec agreement, encoder/log/bus, the C99 codec test,
# and the consumers (vio-can-monitor, decode_candump, log2asc) reading logs written by the firmware.
vio_add_test(can_dbc_test LABELS unit SOURCES can_dbc_test.cpp LIBS vio::firmware_can)
target_compile_definitions(can_dbc_test PRIVATE VIO_CAN_DBC_PATH="${PROJECT_SOURCE_DIR}/firmware/can/vio.dbc")
vio_add_test(can_encoder_test LABELS unit SOURCES can_encoder_test.cpp LIBS vio::firmware_can vio::rt_alloc_guard)

add_executable(can_codec_c_test can_codec_c_test.c)
target_link_libraries(can_codec_c_test PRIVATE vio::can_c)
vio_c99_defaults(can_codec_c_test)
add_test(NAME can_codec_c_test COMMAND can_codec_c_test)
set_tests_properties(can_codec_c_test PROPERTIES LABELS unit TIMEOUT 60)

add_executable(can_log_fixture can_log_fixture.cpp)
target_link_libraries(can_log_fixture PRIVATE vio::firmware_can)
vio_target_defaults(can_log_fixture)
set(_can_fixture_dir ${CMAKE_CURRENT_BINARY_DIR}/can_fixture)
add_test(NAME can_log_fixture COMMAND can_log_fixture ${_can_fixture_dir})
set_tests_properties(can_log_fixture PROPERTIES LABELS unit TIMEOUT 60 FIXTURES_SETUP can_logs)

# The python3 that has python-can (a pyenv or venv python3 first on PATH may not).
function(_vio_can_python_has_can result candidate)
  execute_process(COMMAND ${candidate} -c "import can" RESULT_VARIABLE _rc OUTPUT_QUIET ERROR_QUIET)
  if(NOT _rc EQUAL 0)
    set(${result} FALSE PARENT_SCOPE)
  endif()
endfunction()
find_program(VIO_CAN_PYTHON3 NAMES python3 VALIDATOR _vio_can_python_has_can
  DOC "python3 with python-can, for the vio-can-monitor test")
if(NOT VIO_CAN_PYTHON3)
  find_program(VIO_CAN_PYTHON3 NAMES python3)  # runs the test, which then reports SKIP
endif()
if(VIO_CAN_PYTHON3)
  add_test(NAME can_monitor_decodes_firmware_log
    COMMAND ${VIO_CAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/can_monitor_test.py
      ${PROJECT_SOURCE_DIR}/tools/vio-can-monitor ${_can_fixture_dir} ${CMAKE_CURRENT_BINARY_DIR}/can_monitor)
  set_tests_properties(can_monitor_decodes_firmware_log PROPERTIES LABELS unit TIMEOUT 120
    FIXTURES_REQUIRED can_logs SKIP_RETURN_CODE 77)
endif()

# The C example consumer decodes the same logs: every epoch, no gap, no bad line. The emulator (qemu
# in the aarch64 preset) is spelled out because CMake adds it only to commands that name a target.
list(JOIN CMAKE_CROSSCOMPILING_EMULATOR " " _vio_emulator)
add_test(NAME can_decode_candump_example
  COMMAND sh -c "${_vio_emulator} '$<TARGET_FILE:vio-can-decode-candump>' < '${_can_fixture_dir}/can_fixture.log' | tail -n 1")
set_tests_properties(can_decode_candump_example PROPERTIES LABELS unit TIMEOUT 60 FIXTURES_REQUIRED can_logs
  PASS_REGULAR_EXPRESSION "summary: lines=11000 vio_frames=11000 other_frames=0 bad_lines=0 epochs=2000 seq_gaps=0")
add_test(NAME can_decode_candump_example_fd
  COMMAND sh -c "${_vio_emulator} '$<TARGET_FILE:vio-can-decode-candump>' < '${_can_fixture_dir}/can_fixture_fd.log' | tail -n 1")
set_tests_properties(can_decode_candump_example_fd PROPERTIES LABELS unit TIMEOUT 60 FIXTURES_REQUIRED can_logs
  PASS_REGULAR_EXPRESSION "summary: lines=2000 vio_frames=2000 other_frames=0 bad_lines=0 epochs=2000 seq_gaps=0")

# can-utils accept the logs: log2asc converts them (one ASC line per frame). Skipped without can-utils.
find_program(VIO_LOG2ASC log2asc)
add_test(NAME can_log2asc_accepts_log
  COMMAND sh -c "if [ -z '${VIO_LOG2ASC}' ] || [ ! -x '${VIO_LOG2ASC}' ]; then echo 'SKIP: log2asc (can-utils) not installed'; exit 77; fi; \
    for f in can_fixture can_fixture_fd; do \
      '${VIO_LOG2ASC}' -I '${_can_fixture_dir}/'$f.log -O '${_can_fixture_dir}/'$f.asc vcan0 || exit 1; \
      n=$(grep -c -E '^ *[0-9]+\\.[0-9]+ +(CANFD +)?[0-9]+ ' '${_can_fixture_dir}/'$f.asc); \
      m=$(wc -l < '${_can_fixture_dir}/'$f.log); echo \"$f: $m frames, $n ASC frame lines\"; \
      [ \"$n\" -eq \"$m\" ] || exit 1; done")
set_tests_properties(can_log2asc_accepts_log PROPERTIES LABELS unit TIMEOUT 60 FIXTURES_REQUIRED can_logs
  SKIP_RETURN_CODE 77)

vio_add_test(pose_publisher_test LABELS unit SOURCES pose_publisher_test.cpp
  LIBS vio::firmware_publisher vio::drivers_fake vio::rt_alloc_guard)

# Inbound CAN (issue 5): VIO_Command in the publisher (set origin, reset, acks), the receive thread
# on a fake bus (allocation guard, a receiver + publisher thread pair), the --can-in log reader and
# the replay input.
vio_add_test(can_commands_test LABELS unit SOURCES can_commands_test.cpp
  LIBS vio::firmware_publisher vio::firmware_can vio::firmware_app vio::drivers_fake vio::drivers_replay
       vio::rt_alloc_guard TIMEOUT 120)
target_compile_definitions(can_commands_test PRIVATE $<$<BOOL:${CMAKE_CROSSCOMPILING}>:VIO_CROSSCOMPILING=1>)
# vio-firmware --replay --can-in end to end on a vio-sim corridor (reset at ~8 s, set origin at ~14 s):
# acks in the --can-log output, ResetCounter, the trajectory, the statistics; a bad --can-in log.
vio_add_test(can_command_replay_test LABELS e2e SOURCES can_command_replay_test.cpp
  LIBS vio::firmware_can vio::tools_sim TIMEOUT 900)
add_dependencies(can_command_replay_test vio-firmware)
target_compile_definitions(can_command_replay_test PRIVATE VIO_FIRMWARE_BIN="$<TARGET_FILE:vio-firmware>"
  $<$<BOOL:${CMAKE_CROSSCOMPILING}>:VIO_CROSSCOMPILING=1>)

# Wheel odometry end to end: vio-sim's VIO_WheelSpeed log through --can-in into the smoother.
vio_add_test(wheel_speed_replay_test LABELS e2e SOURCES wheel_speed_replay_test.cpp
  LIBS vio::tools_sim vio::core_trajectory TIMEOUT 900)
add_dependencies(wheel_speed_replay_test vio-firmware)
target_compile_definitions(wheel_speed_replay_test PRIVATE VIO_FIRMWARE_BIN="$<TARGET_FILE:vio-firmware>"
  $<$<BOOL:${CMAKE_CROSSCOMPILING}>:VIO_CROSSCOMPILING=1>)

# The same recording replayed twice by the vio-firmware binary gives the same trajectory.
vio_add_test(replay_determinism_test LABELS e2e SOURCES replay_determinism_test.cpp
  LIBS vio::tools_sim vio::core_trajectory TIMEOUT 600)
add_dependencies(replay_determinism_test vio-firmware)
target_compile_definitions(replay_determinism_test PRIVATE VIO_FIRMWARE_BIN="$<TARGET_FILE:vio-firmware>"
  $<$<BOOL:${CMAKE_CROSSCOMPILING}>:VIO_CROSSCOMPILING=1>)

# Fault matrix, IMU timestamps: a vio-sim recording with dup/ooo/jump stamps replayed (skip mode)
# through pipeline + InertialOnlyEstimator + PosePublisher -> FakeCanBus.
vio_add_test(replay_timestamp_faults_test LABELS faults SOURCES replay_timestamp_faults_test.cpp
  LIBS vio::firmware_pipeline vio::firmware_estimator vio::firmware_publisher vio::drivers_replay
       vio::drivers_fake vio::tools_sim TIMEOUT 180)

# The visual-inertial estimator end to end on a vio-sim corridor, against the IMU-only stage.
# Label `e2e`: minutes of sensor time through every thread; the release run takes it, the sanitizer
# and cross runs (10-20x slower) leave it to the pipeline's own concurrency tests.
vio_add_test(vi_estimator_replay_test LABELS e2e SOURCES vi_estimator_replay_test.cpp
  LIBS vio::firmware_pipeline vio::firmware_estimator vio::firmware_publisher vio::firmware_config
       vio::drivers_replay vio::core_trajectory vio::tools_sim TIMEOUT 900)
target_compile_definitions(vi_estimator_replay_test PRIVATE VIO_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")

# Board configuration (firmware/config/firmware_config.hpp, docs/config.md), its mapping onto the
# pipeline and CAN (firmware/app), and the systemd notification protocol (firmware/health).
vio_add_test(firmware_config_test LABELS unit SOURCES firmware_config_test.cpp LIBS vio::firmware_config)
target_compile_definitions(firmware_config_test PRIVATE VIO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
vio_add_test(board_config_test LABELS unit SOURCES board_config_test.cpp LIBS vio::firmware_app)
vio_add_test(run_stats_test LABELS unit SOURCES run_stats_test.cpp LIBS vio::firmware_app)
vio_add_test(sd_notify_test LABELS unit SOURCES sd_notify_test.cpp LIBS vio::firmware_health)
# The vio-firmware process: signals, systemd notifications on a socket of the test, exit codes.
vio_add_test(firmware_process_test LABELS unit SOURCES firmware_process_test.cpp TIMEOUT 120)
add_dependencies(firmware_process_test vio-firmware)
target_compile_definitions(firmware_process_test PRIVATE VIO_FIRMWARE_BIN="$<TARGET_FILE:vio-firmware>"
  VIO_SOURCE_DIR="${PROJECT_SOURCE_DIR}" VIO_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data"
  $<$<BOOL:${CMAKE_CROSSCOMPILING}>:VIO_CROSSCOMPILING=1>)
# The systemd unit (systemd-analyze verify; SKIP without it) and the .deb (cpack, dpkg-deb, dpkg -x).
add_test(NAME systemd_unit_verify
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/systemd_unit_test.sh ${PROJECT_SOURCE_DIR}/firmware/systemd/vio-firmware.service
    $<TARGET_FILE:vio-firmware> ${CMAKE_CURRENT_BINARY_DIR}/systemd_unit)
set_tests_properties(systemd_unit_verify PROPERTIES LABELS unit TIMEOUT 60 SKIP_RETURN_CODE 77)
get_property(_vio_deb_arch GLOBAL PROPERTY VIO_DEB_ARCHITECTURE)
add_test(NAME deb_package
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/deb_package_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR}
    ${CMAKE_CURRENT_BINARY_DIR}/deb_package ${_vio_deb_arch})
set_tests_properties(deb_package PROPERTIES LABELS unit TIMEOUT 120 SKIP_RETURN_CODE 77)
vio_add_test(pipeline_progress_test LABELS unit SOURCES pipeline_progress_test.cpp
  LIBS vio::firmware_pipeline vio::firmware_health vio::drivers_fake)
vio_add_test(vi_estimator_faults_test LABELS faults SOURCES vi_estimator_faults_test.cpp
  LIBS vio::firmware_pipeline vio::firmware_estimator vio::firmware_publisher vio::firmware_config
       vio::drivers_replay vio::core_trajectory vio::tools_sim TIMEOUT 900)

# Fault matrix, IMU / camera input / camera time / CAN (issue 7; tests/firmware/fault_case_support.hpp).
# Each case prints one "FAULT-TABLE | case | expectation | measured" line for tools/fault-table.sh.
vio_add_test(vi_imu_faults_test LABELS faults SOURCES vi_imu_faults_test.cpp
  LIBS vio::firmware_pipeline vio::firmware_estimator vio::firmware_publisher vio::firmware_config
       vio::drivers_replay vio::core_trajectory vio::tools_sim TIMEOUT 600)
vio_add_test(vi_camera_input_faults_test LABELS faults SOURCES vi_camera_input_faults_test.cpp
  LIBS vio::firmware_pipeline vio::firmware_estimator vio::firmware_publisher vio::firmware_config
       vio::drivers_replay vio::core_trajectory vio::tools_sim VioOpenCV::imgcodecs TIMEOUT 600)
vio_add_test(can_bus_faults_test LABELS faults SOURCES can_bus_faults_test.cpp
  LIBS vio::firmware_pipeline vio::firmware_estimator vio::firmware_publisher vio::firmware_config
       vio::drivers_replay vio::drivers_fake vio::core_trajectory vio::tools_sim TIMEOUT 300)

# Soak (issue 7, label bench: not in the default run): RSS, fds, IMU drops and latency per tenth of a
# long replay through the pipeline with the visual-inertial estimator. tools/soak.sh runs the
# 1-hour max-speed and the 10-minute 1x loaded versions by hand.
add_executable(soak_bench soak_bench.cpp)
target_link_libraries(soak_bench PRIVATE vio::firmware_pipeline vio::firmware_estimator vio::firmware_publisher
  vio::firmware_config vio::drivers_replay vio::drivers_fake vio::tools_sim)
vio_target_defaults(soak_bench)
add_test(NAME soak_max_speed_1h COMMAND sh ${PROJECT_SOURCE_DIR}/tools/soak.sh ${PROJECT_BINARY_DIR} max 3600)
set_tests_properties(soak_max_speed_1h PROPERTIES LABELS bench TIMEOUT 10800)
add_test(NAME soak_1x_loaded_10min COMMAND sh ${PROJECT_SOURCE_DIR}/tools/soak.sh ${PROJECT_BINARY_DIR} loaded 600)
set_tests_properties(soak_1x_loaded_10min PROPERTIES LABELS bench TIMEOUT 1800)
# Valgrind memcheck of vio-firmware on a 3 s replay (SKIP without valgrind); label bench: slow.
add_test(NAME valgrind_memcheck_replay
  COMMAND sh ${PROJECT_SOURCE_DIR}/tools/valgrind-replay.sh ${PROJECT_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR}/valgrind_replay 3)
set_tests_properties(valgrind_memcheck_replay PROPERTIES LABELS "bench;valgrind" TIMEOUT 1800 SKIP_RETURN_CODE 77)

# vio-firmware --record (firmware/app/sensor_recorder): fakes -> pipeline -> recorder -> EurocDataset,
# compared exactly, and the recording replayed by vio-firmware.
vio_add_test(sensor_recorder_test LABELS unit SOURCES sensor_recorder_test.cpp
  LIBS vio::firmware_app vio::firmware_pipeline vio::drivers_fake vio::drivers_replay vio::rt_alloc_guard TIMEOUT 180)
add_dependencies(sensor_recorder_test vio-firmware)
target_compile_definitions(sensor_recorder_test PRIVATE VIO_FIRMWARE_BIN="$<TARGET_FILE:vio-firmware>"
  $<$<BOOL:${CMAKE_CROSSCOMPILING}>:VIO_CROSSCOMPILING=1>)
