# Standalone project (not part of the repository's build): our EuRoC runner for OpenVINS, linked
# against an OpenVINS ROS-free build made outside this checkout. See README.md.
#
#   cmake -S tools/peers/openvins -B <build> -G Ninja -DCMAKE_BUILD_TYPE=Release \
#         -DOPENVINS_SOURCE_DIR=<open_vins checkout> -DOPENVINS_BUILD_DIR=<its ov_msckf build>
#   cmake --build <build>
cmake_minimum_required(VERSION 3.25)
project(vio_peer_openvins LANGUAGES CXX)

set(OPENVINS_SOURCE_DIR "" CACHE PATH "OpenVINS checkout (holds ov_core/, ov_init/, ov_msckf/)")
set(OPENVINS_BUILD_DIR "" CACHE PATH "Its ROS-free ov_msckf build tree (holds libov_msckf_lib.so)")
option(VIO_WERROR "Treat our warnings as errors" ON)

foreach(_d ov_core/src ov_init/src ov_msckf/src)
  if(NOT EXISTS "${OPENVINS_SOURCE_DIR}/${_d}")
    message(FATAL_ERROR "OPENVINS_SOURCE_DIR='${OPENVINS_SOURCE_DIR}': no ${_d}/ there (expected an open_vins checkout)")
  endif()
endforeach()
find_library(OPENVINS_MSCKF_LIBRARY NAMES ov_msckf_lib PATHS "${OPENVINS_BUILD_DIR}" NO_DEFAULT_PATH)
if(NOT OPENVINS_MSCKF_LIBRARY)
  message(FATAL_ERROR "OPENVINS_BUILD_DIR='${OPENVINS_BUILD_DIR}': no libov_msckf_lib there "
                      "(cmake -S <open_vins>/ov_msckf -B <dir> -DENABLE_ROS=OFF; cmake --build <dir> --target ov_msckf_lib)")
endif()

# The repository's warning set for our own source (the OpenVINS headers come in as SYSTEM).
include(${CMAKE_CURRENT_LIST_DIR}/../../../cmake/VioTarget.cmake)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
# calib3d: the inline camera models in ov_core/src/cam (cv::fisheye, cv::undistortPoints).
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs calib3d)
find_package(Boost REQUIRED COMPONENTS filesystem system)

# One imported target for the OpenVINS library (ov_msckf_lib carries ov_core and ov_init when built
# without ROS). Its headers need the definitions it was compiled with.
add_library(openvins_msckf SHARED IMPORTED)
set_target_properties(openvins_msckf PROPERTIES
  IMPORTED_LOCATION "${OPENVINS_MSCKF_LIBRARY}"
  INTERFACE_INCLUDE_DIRECTORIES "${OPENVINS_SOURCE_DIR}/ov_msckf/src;${OPENVINS_SOURCE_DIR}/ov_core/src;${OPENVINS_SOURCE_DIR}/ov_init/src"
  INTERFACE_SYSTEM_INCLUDE_DIRECTORIES "${OPENVINS_SOURCE_DIR}/ov_msckf/src;${OPENVINS_SOURCE_DIR}/ov_core/src;${OPENVINS_SOURCE_DIR}/ov_init/src"
  INTERFACE_COMPILE_DEFINITIONS "ROS_AVAILABLE=0;ENABLE_ARUCO_TAGS=1")
target_link_libraries(openvins_msckf INTERFACE Eigen3::Eigen ${OpenCV_LIBS} Boost::filesystem Boost::system)

add_executable(openvins_euroc_runner openvins_euroc_runner.cpp)
vio_target_defaults(openvins_euroc_runner)
target_include_directories(openvins_euroc_runner SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(openvins_euroc_runner PRIVATE openvins_msckf)
