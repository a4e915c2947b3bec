# socketcan: hal::CanBus on Linux SocketCAN (raw CAN sockets, classic and FD, kernel receive
# timestamps, error frames, a bounded user-space transmit queue with per-frame deadlines, reopen
# with back-off). The system calls go through CanSocketOps so host tests can fake the kernel.
add_library(vio_drivers_socketcan STATIC
  src/socketcan_frame.cpp
  src/can_error_frame.cpp
  src/linux_can_socket_ops.cpp
  src/socketcan_bus.cpp)
add_library(vio::drivers_socketcan ALIAS vio_drivers_socketcan)
target_include_directories(vio_drivers_socketcan PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(vio_drivers_socketcan PUBLIC vio::hal vio::rt)
vio_target_defaults(vio_drivers_socketcan)
