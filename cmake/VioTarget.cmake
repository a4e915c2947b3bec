# vio_target_defaults(<target>): the project's warnings, sanitizers and tuning, attached to one target.
# Third-party headers come in as SYSTEM includes (imported targets), so -Werror judges our code only.
function(vio_target_defaults target)
  target_compile_features(${target} PUBLIC cxx_std_20)
  target_compile_options(${target} PRIVATE
    -Wall -Wextra -Wpedantic -Wconversion -Wshadow -Wnon-virtual-dtor -Wold-style-cast
    -Wcast-align -Woverloaded-virtual -Wnull-dereference -Wdouble-promotion -Wformat=2
    -Wimplicit-fallthrough)
  if(VIO_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
  if(VIO_NATIVE)
    target_compile_options(${target} PRIVATE -march=native)
  endif()
  if(VIO_SANITIZE)
    list(JOIN VIO_SANITIZE "," _san)
    target_compile_options(${target} PRIVATE -fsanitize=${_san} -fno-omit-frame-pointer -fno-sanitize-recover=all)
    target_link_options(${target} PUBLIC -fsanitize=${_san})
  endif()
endfunction()

# vio_add_test(<name> LABELS <l...> SOURCES <src...> LIBS <lib...> [TIMEOUT s])
# One executable per test program; GoogleTest cases are registered individually with their labels.
function(vio_add_test name)
  cmake_parse_arguments(A "" "TIMEOUT" "LABELS;SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${A_SOURCES})
  vio_target_defaults(${name})
  target_link_libraries(${name} PRIVATE ${A_LIBS} GTest::gtest GTest::gtest_main)
  if(NOT A_TIMEOUT)
    set(A_TIMEOUT 120)
  endif()
  include(GoogleTest)
  gtest_discover_tests(${name}
    DISCOVERY_MODE PRE_TEST
    DISCOVERY_TIMEOUT 60
    PROPERTIES LABELS "${A_LABELS}" TIMEOUT ${A_TIMEOUT}
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
endfunction()
