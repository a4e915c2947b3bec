# tools: host executables around the firmware (evaluation, simulation).
add_subdirectory(eval)
add_subdirectory(sim)
