option(VIO_FUZZ "Build libFuzzer targets (needs clang)" OFF)
set(VIO_FUZZ_SECONDS 60 CACHE STRING "Length of the CI fuzz run per target (label fuzz)")
set(VIO_FUZZ_LONG_S 900 CACHE STRING "Length of the long fuzz run per target (label fuzz-long)")

# vio_target_sanitizers(<target>): the VIO_SANITIZE sanitizers, for C and C++ targets alike.
function(vio_target_sanitizers target)
  if(VIO_SANITIZE)
    list(JOIN VIO_SANITIZE "," _san)
    target_compile_options(${target} PRIVATE -fsanitize=${_san} -fno-omit-frame-pointer -fno-sanitize-recover=all)
    # The sanitizers' inserted checks make GCC's -Wnull-dereference flag libstdc++'s own code
    # (std::vector::size after inlining), and GCC 12's -Wmaybe-uninitialized flag std::function
    # inside std::regex's compiler; the sanitizers themselves catch the real faults.
    target_compile_options(${target} PRIVATE $<$<COMPILE_LANGUAGE:CXX>:-Wno-null-dereference>)
    if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")  # clang (the fuzz preset) has no such option
      target_compile_options(${target} PRIVATE $<$<COMPILE_LANGUAGE:CXX>:-Wno-maybe-uninitialized>)
    endif()
    target_link_options(${target} PUBLIC -fsanitize=${_san})
  endif()
endfunction()

# vio_target_defaults(<target>): the project's warnings, sanitizers and tuning, attached to one target.
# Third-party headers come in as SYSTEM includes (imported targets), so -Werror judges our code only.
function(vio_target_defaults target)
  target_compile_features(${target} PUBLIC cxx_std_20)
  target_compile_options(${target} PRIVATE
    -Wall -Wextra -Wpedantic -Wconversion -Wshadow -Wnon-virtual-dtor -Wold-style-cast
    -Wcast-align -Woverloaded-virtual -Wnull-dereference -Wdouble-promotion -Wformat=2
    -Wimplicit-fallthrough)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    # GCC 12 reports -Wrestrict inside libstdc++'s std::string operator+ at -O3, a known false
    # positive (GCC bug 105329, fixed in 13); it would make every string concatenation an error.
    target_compile_options(${target} PRIVATE -Wno-restrict)
  endif()
  if(VIO_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
  if(VIO_NATIVE)
    target_compile_options(${target} PRIVATE -march=native)
  endif()
  if(VIO_FUZZ AND CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    # Coverage instrumentation for libFuzzer in every library, so a fuzzer explores the parser it
    # links, not only its own entry point; the fuzzer executables add -fsanitize=fuzzer at link.
    target_compile_options(${target} PRIVATE -fsanitize=fuzzer-no-link)
  endif()
  vio_target_sanitizers(${target})
endfunction()

# vio_c99_defaults(<target>): plain C99 targets (the CAN codec for MCU consumers): no extensions, the
# warnings MCU compilers are run with.
function(vio_c99_defaults target)
  set_target_properties(${target} PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wconversion -Wshadow -Wdouble-promotion)
  if(VIO_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
  vio_target_sanitizers(${target})
  target_link_libraries(${target} PRIVATE m)
endfunction()

# vio_add_test(<name> LABELS <l...> SOURCES <src...> LIBS <lib...> [TIMEOUT s])
# One executable per test program; GoogleTest cases are registered individually with their labels.
# One label per program: gtest_discover_tests writes the properties unquoted, so a list would be
# split into property/value pairs. The fault matrix is label `faults` and long end-to-end replays
# `e2e` (both run by the release preset; the sanitizer and cross presets run `unit`).
# A program whose label is not in VIO_TEST_LABELS (when that is set) is defined but left out of `all`
# and of CTest: the sanitizer and cross presets run only `unit`, so they need not compile the rest,
# except the programs named in VIO_TEST_PROGRAMS (the sanitizer presets' cheap fault cases).
function(vio_add_test name)
  cmake_parse_arguments(A "" "TIMEOUT" "LABELS;SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${A_SOURCES})
  vio_target_defaults(${name})
  target_link_libraries(${name} PRIVATE ${A_LIBS} GTest::gtest GTest::gtest_main)
  # VIO_TEST_COMPILE_OPTIONS: the sanitizer and cross presets compile the test programs' own code at
  # -O1 (without debug info under the sanitizers). The libraries under test keep the preset's flags
  # (-O2 -g1: where a report points, with lines), and the test sources, more than half of an
  # ASan+UBSan build's compile time, compile about 40 % faster.
  target_compile_options(${name} PRIVATE ${VIO_TEST_COMPILE_OPTIONS})
  if(VIO_TEST_LABELS AND NOT A_LABELS IN_LIST VIO_TEST_LABELS AND NOT name IN_LIST VIO_TEST_PROGRAMS)
    set_target_properties(${name} PROPERTIES EXCLUDE_FROM_ALL TRUE)
    return()
  endif()
  if(NOT A_TIMEOUT)
    set(A_TIMEOUT 120)
  endif()
  if(CMAKE_CROSSCOMPILING_EMULATOR)
    math(EXPR A_TIMEOUT "${A_TIMEOUT} * 4")  # user-mode qemu runs the cross build's tests 3-5x slower
  endif()
  include(GoogleTest)
  gtest_discover_tests(${name}
    DISCOVERY_MODE PRE_TEST
    DISCOVERY_TIMEOUT 60
    PROPERTIES LABELS "${A_LABELS}" TIMEOUT ${A_TIMEOUT}
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
endfunction()

# vio_add_fuzzer(<name> SOURCES <src...> LIBS <lib...> CORPUS <dir>)
# A libFuzzer target (a source defining LLVMFuzzerTestOneInput). With clang and VIO_FUZZ=ON (preset
# `fuzz`) it is built with -fsanitize=fuzzer and registered twice: label `fuzz` (a 60 s run from the
# seed corpus, as CI does) and `fuzz-long` (VIO_FUZZ_LONG_S seconds). With any other compiler the same
# source is linked against tests/fuzz/replay_corpus_main.cpp and replays the seed corpus and every
# saved finding as a `unit` regression test.
function(vio_add_fuzzer name)
  cmake_parse_arguments(A "" "CORPUS" "SOURCES;LIBS" ${ARGN})
  if(VIO_FUZZ AND CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    add_executable(${name} ${A_SOURCES})
    vio_target_defaults(${name})
    target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
    target_link_libraries(${name} PRIVATE ${A_LIBS})
    if(NOT TARGET vio_fuzzers)
      add_custom_target(vio_fuzzers)  # `cmake --build --preset fuzz --target vio_fuzzers`: fuzzers only
    endif()
    add_dependencies(vio_fuzzers ${name})
    set(_work ${CMAKE_CURRENT_BINARY_DIR}/${name}-corpus)
    add_test(NAME ${name}.fuzz
      COMMAND ${CMAKE_COMMAND} -E env sh -c
        "mkdir -p '${_work}' && exec '$<TARGET_FILE:${name}>' -max_total_time=${VIO_FUZZ_SECONDS} -timeout=10 -rss_limit_mb=2048 -artifact_prefix='${CMAKE_CURRENT_BINARY_DIR}/${name}-' '${_work}' '${A_CORPUS}'")
    set_tests_properties(${name}.fuzz PROPERTIES LABELS fuzz TIMEOUT 600)
    add_test(NAME ${name}.fuzz-long
      COMMAND ${CMAKE_COMMAND} -E env sh -c
        "mkdir -p '${_work}' && exec '$<TARGET_FILE:${name}>' -max_total_time=${VIO_FUZZ_LONG_S} -timeout=10 -rss_limit_mb=2048 -artifact_prefix='${CMAKE_CURRENT_BINARY_DIR}/${name}-' '${_work}' '${A_CORPUS}'")
    set_tests_properties(${name}.fuzz-long PROPERTIES LABELS fuzz-long TIMEOUT 7200)
  else()
    add_executable(${name} ${A_SOURCES} ${PROJECT_SOURCE_DIR}/tests/fuzz/replay_corpus_main.cpp)
    vio_target_defaults(${name})
    target_link_libraries(${name} PRIVATE ${A_LIBS})
    add_test(NAME ${name}.corpus COMMAND ${name} ${A_CORPUS})
    set_tests_properties(${name}.corpus PROPERTIES LABELS unit TIMEOUT 120)
  endif()
endfunction()
