# Tests of rt/. Stress tests (SpscRingStress, LatestValueStress, LatencyHistogramStress) are `unit`
# too: ~1-2 s each in release, 10x fewer items under TSan.
vio_add_test(rt_spsc_ring_test LABELS unit SOURCES spsc_ring_test.cpp LIBS vio::rt)
vio_add_test(rt_latest_value_test LABELS unit SOURCES latest_value_test.cpp LIBS vio::rt)
vio_add_test(rt_latency_histogram_test LABELS unit SOURCES latency_histogram_test.cpp LIBS vio::rt)
vio_add_test(rt_clock_test LABELS unit SOURCES clock_test.cpp LIBS vio::rt)
vio_add_test(rt_thread_test LABELS unit SOURCES rt_thread_test.cpp LIBS vio::rt)
# Links the operator new/delete replacement: keep it in its own executable.
vio_add_test(rt_alloc_guard_test LABELS unit SOURCES alloc_guard_test.cpp LIBS vio::rt_alloc_guard)

if(VIO_BUILD_BENCHMARKS)
  add_executable(rt_spsc_ring_bench spsc_ring_bench.cpp)
  vio_target_defaults(rt_spsc_ring_bench)
  target_link_libraries(rt_spsc_ring_bench PRIVATE vio::rt benchmark::benchmark)
  add_test(NAME rt.spsc_ring_bench
    COMMAND rt_spsc_ring_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true)
  set_tests_properties(rt.spsc_ring_bench PROPERTIES LABELS bench TIMEOUT 600)
endif()
