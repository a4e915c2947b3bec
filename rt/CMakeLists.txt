# rt: real-time primitives (lock-free rings, latest-value channel, threads, clocks, histograms).
# Knows nothing of VIO.
add_library(vio_rt INTERFACE)
add_library(vio::rt ALIAS vio_rt)
target_include_directories(vio_rt INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(vio_rt INTERFACE Threads::Threads)
