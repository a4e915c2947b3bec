# Hardware-in-loop tests: real kernel drivers (vcan first) in a qemu guest booting Debian's own
# kernel (run-guest.sh; docs/hil.md). Label `hil` only: `ctest -L hil`. They skip (exit 77) where
# qemu, the kernel image or busybox is missing.

# Runs inside the guest, not on the host: a plain executable, not a vio_add_test().
add_executable(socketcan_hil_test socketcan_hil_test.cpp)
vio_target_defaults(socketcan_hil_test)
target_link_libraries(socketcan_hil_test PRIVATE
  vio::drivers_socketcan vio::firmware_can vio::rt_alloc_guard GTest::gtest GTest::gtest_main)

set(VIO_HIL_TIMEOUT_S 600 CACHE STRING "Whole qemu guest run of one HIL test, boot included")
add_test(NAME hil.socketcan
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run-guest.sh
    --work ${CMAKE_CURRENT_BINARY_DIR}/socketcan-guest
    --timeout ${VIO_HIL_TIMEOUT_S}
    socketcan=$<TARGET_FILE:socketcan_hil_test>)
set_tests_properties(hil.socketcan PROPERTIES
  LABELS hil SKIP_RETURN_CODE 77 TIMEOUT 660 RUN_SERIAL TRUE)
