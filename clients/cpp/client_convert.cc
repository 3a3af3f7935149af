#include "clients/cpp/client_convert.h"

#include "absl/strings/str_cat.h"

namespace atom::client {

absl::Status PredictionFromProto(const v1::Prediction& proto, int step, const SceneSpec& scene, Prediction* out) {
  const int n = scene.num_agents();
  if (proto.trajectories_size() != n) {
    return absl::InternalError(
        absl::StrCat("prediction: ", proto.trajectories_size(), " trajectories for ", n, " agents"));
  }
  for (int i = 0; i < n; ++i) {
    if (proto.trajectories(i).xy_size() % 2 != 0) {
      return absl::InternalError(absl::StrCat("prediction.trajectories[", i, "]: odd length"));
    }
  }
  const int l = proto.theta_mean_size();
  if (proto.theta_cov_size() != l * l) {
    return absl::InternalError(
        absl::StrCat("prediction: theta_cov has ", proto.theta_cov_size(), " entries for a theta of size ", l));
  }
  convert::PredictionFromProto(proto, step, out);
  return absl::OkStatus();
}

absl::Status PlanFromProto(const v1::PlanResponse& proto, Plan* out) {
  if (proto.trajectory_xy_size() % 2 != 0) return absl::InternalError("plan: trajectory_xy has an odd length");
  convert::PlanFromProto(proto, out);
  return absl::OkStatus();
}

}  // namespace atom::client
