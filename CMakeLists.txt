cmake_minimum_required(VERSION 3.25)
project(vio_firmware VERSION 0.1.0 LANGUAGES C CXX)
# C only for the dependency-free C99 CAN codec (firmware/can/include/vio_can.h) and its tests.

# Options. Compile flags are attached to targets (cmake/VioTarget.cmake), never set globally.
option(VIO_WERROR "Treat warnings as errors (on in every preset)" OFF)
option(VIO_NATIVE "Tune for the build machine's CPU (-march=native); breaks cross builds" OFF)
set(VIO_SANITIZE "" CACHE STRING "Sanitizers for every project target: '', 'address;undefined' or 'thread'")
option(VIO_BUILD_TESTS "Build the test suite" ON)
option(VIO_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
set(VIO_TEST_LABELS "" CACHE STRING
  "Build and register only the test programs of these CTest labels (e.g. 'unit'); empty: all")
set(VIO_TEST_PROGRAMS "" CACHE STRING
  "Test programs built and registered whatever their label (VIO_TEST_LABELS), e.g. a few fault cases")
set(VIO_TEST_COMPILE_OPTIONS "" CACHE STRING "Extra compile options of the test programs (e.g. '-O1;-g0')")
set(VIO_TEST_MODULES "" CACHE STRING
  "Build only the tests of these layers (rt hal drivers vio_core firmware tools); empty: all")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
# Contract: binaries of a preset land in build/<preset>/bin/.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
include(VioTarget)

find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(VioOpenCV REQUIRED COMPONENTS core imgproc video features2d calib3d imgcodecs)
find_package(yaml-cpp REQUIRED)

if(VIO_BUILD_TESTS OR VIO_FUZZ)
  enable_testing()
endif()
if(VIO_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
if(VIO_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

# Dependencies run one way: rt <- hal <- drivers <- firmware; vio_core <- rt (+ Eigen, OpenCV).
add_subdirectory(rt)
add_subdirectory(hal)
add_subdirectory(vio_core)
add_subdirectory(drivers)
add_subdirectory(firmware)
add_subdirectory(tools)
if(VIO_BUILD_TESTS)
  add_subdirectory(tests)
endif()
