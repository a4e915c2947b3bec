# Cross toolchain for arm64 (aarch64) Linux boards: Debian's g++-aarch64-linux-gnu against the arm64
# tree built by toolchain/make-arm64-sysroot.sh; test programs run under user-mode qemu.
#
#   toolchain/make-arm64-sysroot.sh build/sysroot-arm64
#   cmake --preset aarch64 && cmake --build --preset aarch64 && ctest --preset aarch64
#
# The sysroot comes from the cache variable VIO_ARM64_SYSROOT (the preset sets it), else the
# environment variable of the same name, else <source>/build/sysroot-arm64. See docs/cross-build.md.

set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(VIO_ARM64_TRIPLET aarch64-linux-gnu)

# CMake reads the toolchain file several times (once per try_compile project too): forward the
# sysroot variable into those, where neither the preset's -D nor the source dir is known.
list(APPEND CMAKE_TRY_COMPILE_PLATFORM_VARIABLES VIO_ARM64_SYSROOT)

if(NOT VIO_ARM64_SYSROOT)
  if(DEFINED ENV{VIO_ARM64_SYSROOT} AND NOT "$ENV{VIO_ARM64_SYSROOT}" STREQUAL "")
    set(VIO_ARM64_SYSROOT "$ENV{VIO_ARM64_SYSROOT}")
  else()
    get_filename_component(VIO_ARM64_SYSROOT "${CMAKE_CURRENT_LIST_DIR}/../build/sysroot-arm64" ABSOLUTE)
  endif()
endif()
get_filename_component(VIO_ARM64_SYSROOT "${VIO_ARM64_SYSROOT}" ABSOLUTE)
set(VIO_ARM64_SYSROOT "${VIO_ARM64_SYSROOT}" CACHE PATH
    "arm64 sysroot made by toolchain/make-arm64-sysroot.sh")

# Any arm64 Debian-style tree will do (e.g. a copy of a board's root file system with the -dev packages);
# the glibc multiarch header folder is what the compiler cannot do without.
if(NOT EXISTS "${VIO_ARM64_SYSROOT}/usr/include/${VIO_ARM64_TRIPLET}/bits")
  message(FATAL_ERROR
    "aarch64 cross build: no arm64 sysroot at '${VIO_ARM64_SYSROOT}' (VIO_ARM64_SYSROOT).\n"
    "Create it first: run toolchain/make-arm64-sysroot.sh build/sysroot-arm64 "
    "(or set -DVIO_ARM64_SYSROOT=<dir> or the environment variable VIO_ARM64_SYSROOT to an existing tree).")
endif()

# Compilers: the versioned names pin GCC 12, the same major version as the host build and the
# sysroot's libstdc++-12-dev (a newer g++ would need a newer libstdc++ on the board).
find_program(VIO_ARM64_CXX NAMES ${VIO_ARM64_TRIPLET}-g++-12 ${VIO_ARM64_TRIPLET}-g++ REQUIRED
             DOC "arm64 C++ cross compiler")
find_program(VIO_ARM64_CC NAMES ${VIO_ARM64_TRIPLET}-gcc-12 ${VIO_ARM64_TRIPLET}-gcc
             DOC "arm64 C cross compiler")
set(CMAKE_CXX_COMPILER "${VIO_ARM64_CXX}")
if(VIO_ARM64_CC)
  set(CMAKE_C_COMPILER "${VIO_ARM64_CC}")
endif()

set(CMAKE_SYSROOT "${VIO_ARM64_SYSROOT}")
# The library path of the sysroot: libraries that our direct dependencies need (OpenCV -> libtbb,
# libgdal ...) are resolved by ld through -rpath-link, never through the host's folders. blas/ and
# lapack/ are where Debian's alternatives keep libblas.so.3/liblapack.so.3 (OpenCV core needs both).
set(_vio_libdirs
  "${CMAKE_SYSROOT}/lib/${VIO_ARM64_TRIPLET}"
  "${CMAKE_SYSROOT}/usr/lib/${VIO_ARM64_TRIPLET}"
  "${CMAKE_SYSROOT}/usr/lib/${VIO_ARM64_TRIPLET}/blas"
  "${CMAKE_SYSROOT}/usr/lib/${VIO_ARM64_TRIPLET}/lapack")
list(JOIN _vio_libdirs ":" _vio_rpath_link)
foreach(_kind EXE SHARED MODULE)
  set(CMAKE_${_kind}_LINKER_FLAGS_INIT "-Wl,-rpath-link,${_vio_rpath_link}")
endforeach()

# Search: programs (cmake, pkg-config, protoc ...) come from the host; libraries, headers and CMake
# package configs only from the sysroot, so find_package(GTest/Eigen3/yaml-cpp) and
# cmake/FindVioOpenCV.cmake can never pick up the host's amd64 copies.
set(CMAKE_FIND_ROOT_PATH "${CMAKE_SYSROOT}")
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)
set(CMAKE_LIBRARY_ARCHITECTURE ${VIO_ARM64_TRIPLET})

# pkg-config (FindPkgConfig / pkg_check_modules) with the host binary but only the sysroot's .pc
# files, with the sysroot prefixed to the -I/-L paths they print.
set(ENV{PKG_CONFIG_SYSROOT_DIR} "${CMAKE_SYSROOT}")
set(ENV{PKG_CONFIG_LIBDIR}
    "${CMAKE_SYSROOT}/usr/lib/${VIO_ARM64_TRIPLET}/pkgconfig:${CMAKE_SYSROOT}/usr/share/pkgconfig")
set(ENV{PKG_CONFIG_PATH} "")

# Run target programs (add_test commands, gtest_discover_tests' PRE_TEST listing, try_run) under
# user-mode qemu; -L makes the arm64 dynamic loader and libraries come from the sysroot.
find_program(VIO_QEMU_AARCH64 NAMES qemu-aarch64-static qemu-aarch64
             DOC "user-mode qemu for running arm64 test programs on the build machine")
if(VIO_QEMU_AARCH64)
  set(CMAKE_CROSSCOMPILING_EMULATOR "${VIO_QEMU_AARCH64};-L;${CMAKE_SYSROOT}")
else()
  message(WARNING "qemu-aarch64-static not found (toolchain/install-deps.sh --cross): "
                  "the cross build works, but ctest cannot run the arm64 tests here")
endif()
