# gpiod: hal::GpioEdges and hal::GpioOutput on the GPIO character device through libgpiod 1.6
# (Debian 12: libgpiod-dev 1.6.3). Host tests need no GPIO chip; the tests against the kernel's
# gpio-sim run in the qemu guest (tests/hil/gpiod_hil_test.cpp).
find_package(PkgConfig REQUIRED)
pkg_check_modules(VIO_LIBGPIOD REQUIRED IMPORTED_TARGET libgpiod>=1.5)
add_library(vio_drivers_gpiod STATIC
  src/gpiod_chip.cpp
  src/gpiod_edges.cpp
  src/gpiod_output.cpp)
add_library(vio::drivers_gpiod ALIAS vio_drivers_gpiod)
target_include_directories(vio_drivers_gpiod PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(vio_drivers_gpiod PUBLIC vio::hal vio::rt PRIVATE PkgConfig::VIO_LIBGPIOD)
vio_target_defaults(vio_drivers_gpiod)
