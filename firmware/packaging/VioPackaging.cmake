# The board package: install() rules and CPack's DEB generator. In a build folder:
#   cpack -G DEB          -> vio-firmware_<version>_<arch>.deb (amd64 natively, arm64 in the aarch64 preset)
# Layout (Debian policy / FHS):
#   /usr/bin/vio-firmware, /usr/bin/vio-can-decode-candump, /usr/bin/vio-can-monitor (a wrapper that
#       points the monitor at the installed DBC)
#   /lib/systemd/system/vio-firmware.service
#   /etc/vio-firmware/config.yaml                 conffile (dpkg keeps local edits on upgrade)
#   /usr/share/doc/vio-firmware/examples/*.yaml   one commented configuration per board
#   /usr/share/doc/vio-firmware/config.md, copyright
#   /usr/share/vio-firmware/vio.dbc, vio_can.h, vio-can-monitor
# Depends: computed by dpkg-shlibdeps from the binaries (native builds); see below for cross builds.
# Every install() rule is in component "board", so `cmake --install` of other components is unaffected.

set(_vio_pkg_dir ${CMAKE_CURRENT_LIST_DIR})

install(TARGETS vio-firmware vio-can-decode-candump RUNTIME DESTINATION bin COMPONENT board)
install(PROGRAMS ${PROJECT_SOURCE_DIR}/tools/vio-can-monitor DESTINATION share/vio-firmware COMPONENT board)
install(PROGRAMS ${_vio_pkg_dir}/vio-can-monitor.sh DESTINATION bin RENAME vio-can-monitor COMPONENT board)
install(FILES ${PROJECT_SOURCE_DIR}/firmware/can/vio.dbc ${PROJECT_SOURCE_DIR}/firmware/can/include/vio_can.h
  DESTINATION share/vio-firmware COMPONENT board)
install(FILES ${PROJECT_SOURCE_DIR}/firmware/systemd/vio-firmware.service
  DESTINATION /lib/systemd/system COMPONENT board)
install(FILES ${PROJECT_SOURCE_DIR}/firmware/config/boards/raspberry-pi-5.yaml
  DESTINATION /etc/vio-firmware RENAME config.yaml COMPONENT board)
install(FILES
    ${PROJECT_SOURCE_DIR}/firmware/config/boards/raspberry-pi-5.yaml
    ${PROJECT_SOURCE_DIR}/firmware/config/boards/jetson-orin-nano.yaml
    ${PROJECT_SOURCE_DIR}/firmware/config/boards/replay-euroc.yaml
  DESTINATION share/doc/vio-firmware/examples COMPONENT board)
install(FILES ${PROJECT_SOURCE_DIR}/docs/config.md ${_vio_pkg_dir}/copyright
  DESTINATION share/doc/vio-firmware COMPONENT board)

# ---- CPack ----------------------------------------------------------------------------------------
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME vio-firmware)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
# One package with the "board" component only (build dir; project; component; subdirectory).
set(CPACK_INSTALL_CMAKE_PROJECTS "${PROJECT_BINARY_DIR};${PROJECT_NAME};board;/")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "visual-inertial odometry firmware: pose on CAN from camera + IMU")
# The extended description; CPack puts the summary above it as the synopsis line.
set(CPACK_DEBIAN_PACKAGE_DESCRIPTION "vio-firmware runs on a robot's compute board: it reads a camera and an IMU on
pinned real-time threads, estimates the pose and sends it on CAN (classic 2.0A frames or one CAN FD
frame, as /usr/share/vio-firmware/vio.dbc defines them). It replays EuRoC/ASL datasets for
hardware-in-loop tests. Configure /etc/vio-firmware/config.yaml, then enable vio-firmware.service.")
set(CPACK_STRIP_FILES TRUE)  # debug symbols stay in the build tree
set(VIO_DEB_MAINTAINER "vio-firmware developers <vio-firmware@localhost>" CACHE STRING "Maintainer field of the .deb")
set(CPACK_DEBIAN_PACKAGE_MAINTAINER "${VIO_DEB_MAINTAINER}")
set(CPACK_PACKAGE_CONTACT "${VIO_DEB_MAINTAINER}")
set(CPACK_DEBIAN_PACKAGE_SECTION misc)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)  # vio-firmware_<version>_<arch>.deb
# The monitor script needs python3 (and python3-can for live interfaces and logs).
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "python3, python3-can, can-utils")
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION TRUE)
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
  ${_vio_pkg_dir}/conffiles ${_vio_pkg_dir}/postinst ${_vio_pkg_dir}/prerm ${_vio_pkg_dir}/postrm)

# Architecture from the toolchain, not from the build machine's dpkg: arm64 for the aarch64 cross build.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(aarch64|arm64|ARM64)$")
  set(_vio_deb_arch arm64)
elseif(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  set(_vio_deb_arch amd64)
else()
  set(_vio_deb_arch ${CMAKE_SYSTEM_PROCESSOR})
endif()
set(CPACK_DEBIAN_PACKAGE_ARCHITECTURE ${_vio_deb_arch})
set_property(GLOBAL PROPERTY VIO_DEB_ARCHITECTURE ${_vio_deb_arch})  # for tests/firmware (deb_package)

if(NOT CMAKE_CROSSCOMPILING)
  set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
else()
  # The arm64 sysroot is extracted without running dpkg (toolchain/make-arm64-sysroot.sh), so it has
  # no dpkg database for dpkg-shlibdeps. The sysroot is the host's Debian release, package for
  # package, so the package of each NEEDED library is the host's same-named package: the project
  # config file below maps them at cpack time (readelf -d -> dpkg-query on the host).
  set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS OFF)
  set(VIO_DEB_READELF "${CMAKE_READELF}")
  configure_file(${_vio_pkg_dir}/cross_depends.cmake.in ${PROJECT_BINARY_DIR}/vio_cpack_cross_depends.cmake @ONLY)
  set(CPACK_PROJECT_CONFIG_FILE ${PROJECT_BINARY_DIR}/vio_cpack_cross_depends.cmake)
endif()

include(CPack)

# `cmake --build <dir> --target deb`: the package into <dir>/ (what `make deb` should call).
add_custom_target(deb
  COMMAND ${CMAKE_CPACK_COMMAND} -G DEB --config ${PROJECT_BINARY_DIR}/CPackConfig.cmake
  WORKING_DIRECTORY ${PROJECT_BINARY_DIR}
  COMMENT "cpack: vio-firmware_${PROJECT_VERSION}_${_vio_deb_arch}.deb"
  VERBATIM)
add_dependencies(deb vio-firmware vio-can-decode-candump)
