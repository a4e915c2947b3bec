# drivers: implementations of the hal/ interfaces, one folder per device family.
add_subdirectory(fake)
add_subdirectory(replay)
add_subdirectory(socketcan)
