# can: the CAN pose protocol. vio.dbc (for standard tools) and include/vio_can.h (the dependency-free
# C99 codec, for MCU consumers and for the firmware) describe the same frames; see README.md.
add_library(vio_firmware_can STATIC
  src/pose_can_encoder.cpp
  src/candump_log_writer.cpp
  src/candump_log_bus.cpp
  src/can_inbound.cpp
  src/can_inbound_receiver.cpp
  src/candump_log_reader.cpp)
add_library(vio::firmware_can ALIAS vio_firmware_can)
target_include_directories(vio_firmware_can PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# vio::firmware_pipeline for ThreadProgress (the receive thread's liveness for the watchdog).
target_link_libraries(vio_firmware_can PUBLIC vio::hal vio::rt vio::firmware_pipeline Threads::Threads)
vio_target_defaults(vio_firmware_can)


# Header-only C interface target for C consumers inside the tree.
add_library(vio_can_c INTERFACE)
add_library(vio::can_c ALIAS vio_can_c)
target_include_directories(vio_can_c INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)

# Example consumer and test tool: candump -l lines on stdin -> decoded signals on stdout.
add_executable(vio-can-decode-candump examples/decode_candump.c)
target_link_libraries(vio-can-decode-candump PRIVATE vio::can_c)
vio_c99_defaults(vio-can-decode-candump)

# Fuzz target of the decoders (libFuzzer under the `fuzz` preset, corpus replay as a unit test
# otherwise); seed corpus in tests/fuzz/corpus/can_decode_fuzz/.
if(VIO_BUILD_TESTS OR VIO_FUZZ)
  vio_add_fuzzer(can_decode_fuzz
    SOURCES fuzz/can_decode_fuzz.cpp
    LIBS vio::firmware_can
    CORPUS ${PROJECT_SOURCE_DIR}/tests/fuzz/corpus/can_decode_fuzz)
endif()
