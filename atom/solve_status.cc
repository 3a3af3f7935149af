#include "atom/solve_status.h"

namespace atom {

std::string_view SolveStatusName(SolveStatus status) {
  switch (status) {
    case SolveStatus::kConverged:
      return "converged";
    case SolveStatus::kMaxIterations:
      return "max_iterations";
    case SolveStatus::kMaxTime:
      return "max_time";
    case SolveStatus::kNumericalFailure:
      return "numerical_failure";
    case SolveStatus::kCancelled:
      return "cancelled";
  }
  return "unknown";
}

std::optional<SolveStatus> SolveStatusFromName(std::string_view name) {
  for (SolveStatus s : kSolveStatuses) {
    if (SolveStatusName(s) == name) return s;
  }
  return std::nullopt;
}

}  // namespace atom
