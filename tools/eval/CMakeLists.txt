# eval: vio-eval, trajectory accuracy (ATE/RPE).
# vio_tools_eval holds everything behind main() so tests run it in-process; vio-eval is the program.
add_library(vio_tools_eval STATIC
  src/eval_options.cpp
  src/eval_report.cpp
  src/eval_run.cpp
  src/trajectory_plot.cpp)
add_library(vio::tools_eval ALIAS vio_tools_eval)
target_include_directories(vio_tools_eval PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(vio_tools_eval
  PUBLIC vio::core_trajectory
  PRIVATE VioOpenCV::core VioOpenCV::imgproc VioOpenCV::imgcodecs)
vio_target_defaults(vio_tools_eval)

add_executable(vio-eval src/main.cpp)
target_link_libraries(vio-eval PRIVATE vio::tools_eval)
vio_target_defaults(vio-eval)
