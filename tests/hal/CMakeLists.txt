# Tests of hal/.
vio_add_test(hal_types_test LABELS unit SOURCES hal_types_test.cpp LIBS vio::hal)
# rt::BufferPool is written alongside hal/ (it backs hal::Camera's buffers); its test lives here.
vio_add_test(rt_buffer_pool_test LABELS unit SOURCES buffer_pool_test.cpp LIBS vio::rt)
