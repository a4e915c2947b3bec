# Tests sit beside their layer; every CTest case carries a label: unit, hil, faults, fuzz or bench.
# Shared test fixtures (tests/support: child processes, the common IMU noise).
include_directories(${PROJECT_SOURCE_DIR}/tests/support)

add_subdirectory(rt)
add_subdirectory(hal)
add_subdirectory(drivers)
add_subdirectory(vio_core)
add_subdirectory(firmware)
add_subdirectory(tools)
if(NOT VIO_TEST_LABELS OR "hil" IN_LIST VIO_TEST_LABELS)
  add_subdirectory(hil)
endif()
