#include "urcam/solvers/solve.hpp"

#include <algorithm>
#include <stdexcept>

#include "backends.hpp"

namespace urcam::solvers {

std::string_view to_string(SolveStatus status) {
  switch (status) {
    case SolveStatus::kSolved:
      return "solved";
    case SolveStatus::kSolvedToAcceptableLevel:
      return "solved-to-acceptable-level";
    case SolveStatus::kInfeasible:
      return "infeasible";
    case SolveStatus::kMaxIterations:
      return "max-iterations";
    case SolveStatus::kMaxTime:
      return "max-time";
    case SolveStatus::kDiverging:
      return "diverging";
    case SolveStatus::kNumericalFailure:
      return "numerical-failure";
    case SolveStatus::kStalled:
      return "stalled";
    case SolveStatus::kEvaluationError:
      return "evaluation-error";
    case SolveStatus::kInvalidProblem:
      return "invalid-problem";
    case SolveStatus::kFailed:
      return "failed";
  }
  return "unknown";
}

const std::vector<std::string>& solver_names() {
  static const std::vector<std::string> names = {"ipopt", "nlopt-slsqp", "nlopt-mma",
                                                 "nlopt-auglag", "nlopt-lbfgs"};
  return names;
}

std::unique_ptr<NlpSolver> make_solver(std::string_view name) {
  const auto& names = solver_names();
  if (std::find(names.begin(), names.end(), name) == names.end()) {
    std::string expected = "expected one of ";
    for (std::size_t i = 0; i < names.size(); ++i) {
      if (i > 0) expected += ", ";
      expected += names[i];
    }
    throw std::invalid_argument(expected + ", got " + std::string(name));
  }
  if (name == "ipopt") return detail::make_ipopt_solver();
  return detail::make_nlopt_solver(name);
}

}  // namespace urcam::solvers
