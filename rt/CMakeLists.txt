# rt: real-time primitives (lock-free rings, latest-value channel, threads, clocks, histograms).
# Knows nothing of VIO.
add_library(vio_rt STATIC
  src/rt_thread.cpp
  src/process_memory.cpp)
add_library(vio::rt ALIAS vio_rt)
target_include_directories(vio_rt PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(vio_rt PUBLIC Threads::Threads)
vio_target_defaults(vio_rt)

# Test support only: replaces global operator new/delete to count allocations inside marked
# real-time sections (vio/rt/alloc_guard.hpp). Never link it into firmware.
add_library(vio_rt_alloc_guard STATIC
  alloc_guard/alloc_guard.cpp)
add_library(vio::rt_alloc_guard ALIAS vio_rt_alloc_guard)
target_include_directories(vio_rt_alloc_guard PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/alloc_guard/include)
target_link_libraries(vio_rt_alloc_guard PUBLIC vio::rt)
vio_target_defaults(vio_rt_alloc_guard)
