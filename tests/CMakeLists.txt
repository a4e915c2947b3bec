# Tests sit beside their layer; every CTest case carries a label: unit, hil, faults, fuzz or bench.
# Shared test fixtures (tests/support: child processes, the common IMU noise).
include_directories(${PROJECT_SOURCE_DIR}/tests/support)

# VIO_TEST_MODULES picks the layers (empty: all). The TSan preset takes the layers with threads
# (rt, hal, drivers, firmware): vio_core and tools run none, and ThreadSanitizer reports only races
# between threads.
foreach(module rt hal drivers vio_core firmware tools)
  if(NOT VIO_TEST_MODULES OR module IN_LIST VIO_TEST_MODULES)
    add_subdirectory(${module})
  endif()
endforeach()
if(NOT VIO_TEST_LABELS OR "hil" IN_LIST VIO_TEST_LABELS)
  add_subdirectory(hil)
endif()
