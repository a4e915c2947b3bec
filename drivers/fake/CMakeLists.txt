# fake: host-test twins of every hal/ interface. Deterministic (manual time through FakeClock)
# and allocation-free after start.
add_library(vio_drivers_fake STATIC
  src/fake_clock.cpp
  src/fake_imu.cpp
  src/fake_camera.cpp
  src/fake_can_bus.cpp
  src/fake_gpio_edges.cpp
  src/fake_gpio_output.cpp)
add_library(vio::drivers_fake ALIAS vio_drivers_fake)
target_include_directories(vio_drivers_fake PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(vio_drivers_fake PUBLIC vio::hal vio::rt)
vio_target_defaults(vio_drivers_fake)
