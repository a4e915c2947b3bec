# hal: abstract hardware interfaces and plain data types only (no implementations).
add_library(vio_hal INTERFACE)
add_library(vio::hal ALIAS vio_hal)
target_include_directories(vio_hal INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(vio_hal INTERFACE vio::rt)
