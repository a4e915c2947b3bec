// vio-eval: ATE/RPE of a trajectory estimate against ground truth. See usage_text().
#include <exception>
#include <iostream>
#include <string>
#include <vector>

#include "vio/tools/eval/eval_run.hpp"

int main(int argc, char** argv) {
  try {
    const std::vector<std::string> args(argv + 1, argv + argc);
    return vio::tools::run_eval(args, std::cout, std::cerr);
  } catch (const std::exception& e) {
    std::cerr << "vio-eval: internal error: " << e.what() << '\n';
    return 1;
  }
}
