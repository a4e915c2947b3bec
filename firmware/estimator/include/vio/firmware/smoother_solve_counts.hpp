#pragma once
// How the smoother's solves ended (core::SolveStop), counted over a run: whether max_iterations or
// time_budget_ms, not convergence, decide the estimate on this platform and this motion.
#include <cstdint>

namespace vio::firmware {

struct SmootherSolveCounts {
  std::uint64_t solves = 0;
  std::uint64_t iterations = 0;  // summed over the solves
  std::uint64_t converged = 0, iteration_limit = 0, time_budget = 0, no_descent = 0;
};

}  // namespace vio::firmware
