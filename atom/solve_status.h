#pragma once
// How a game solve ended: the iLQ solver's result and the SolverSummary of a prediction.
// The names are the strings of SolverSummary.status in predictor.proto and of the "solver"
// objects in atom-bench's and atom-bridge's JSON output.

#include <cstdint>
#include <optional>
#include <string_view>

namespace atom {

enum class SolveStatus : std::uint8_t {
  kConverged = 0,
  kMaxIterations = 1,
  kMaxTime = 2,  // a time budget or a deadline ran out: the best iterate so far
  kNumericalFailure = 3,
  kCancelled = 4,  // an Interrupt's cancellation (not its deadline: that is kMaxTime)
};

// Every value, in order.
inline constexpr SolveStatus kSolveStatuses[] = {SolveStatus::kConverged, SolveStatus::kMaxIterations,
                                                 SolveStatus::kMaxTime, SolveStatus::kNumericalFailure,
                                                 SolveStatus::kCancelled};

// "converged", "max_iterations", "max_time", "numerical_failure", "cancelled".
std::string_view SolveStatusName(SolveStatus status);
// The inverse of SolveStatusName; nullopt for any other string (including "").
std::optional<SolveStatus> SolveStatusFromName(std::string_view name);

}  // namespace atom
