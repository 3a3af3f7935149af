// OutputWriter: the JSON lines of output.h, built with nlohmann_json.
#include "clients/bridge/output.h"

#include <nlohmann/json.hpp>

namespace atom::bridge {

using json = nlohmann::ordered_json;

namespace {

// Server messages (errors, solver messages) are arbitrary bytes: invalid UTF-8 becomes U+FFFD
// instead of a json::type_error (316) thrown out of the writer.
std::string Dump(const json& j) { return j.dump(-1, ' ', false, json::error_handler_t::replace); }

}  // namespace

void OutputWriter::Write(const std::string& line) {
  *out_ << line << '\n';
  out_->flush();
}

void OutputWriter::Prediction(std::int64_t step, int session, const std::vector<std::int64_t>& ids,
                              const std::vector<AgentKind>& kinds, const JointObservation& observation,
                              const atom::Prediction& prediction, int horizon) {
  const std::size_t n = ids.size();
  const bool has_theta = prediction.theta_mean.size() == static_cast<Eigen::Index>(2 * n);
  json agents = json::array();
  for (std::size_t i = 0; i < n; ++i) {
    const AgentState& s = observation.agents[i];
    json trajectory = json::array();
    const Path2& path = prediction.trajectories[i];
    for (int k = 1; k <= horizon && k < static_cast<int>(path.size()); ++k) {
      trajectory.push_back({path[k].x(), path[k].y()});
    }
    json agent = {{"id", ids[i]},
                  {"kind", std::string(AgentKindName(kinds[i]))},
                  {"x", s.position.x()},
                  {"y", s.position.y()},
                  {"vx", s.velocity.x()},
                  {"vy", s.velocity.y()},
                  {"trajectory", std::move(trajectory)}};
    if (has_theta) agent["theta"] = {prediction.theta_mean(2 * i), prediction.theta_mean(2 * i + 1)};
    agents.push_back(std::move(agent));
  }
  json j = {{"step", step},
            {"t", observation.time},
            {"session", session},
            {"predictor", predictor_},
            {"agents", std::move(agents)}};
  if (has_theta && prediction.theta_cov.rows() == prediction.theta_mean.size() &&
      prediction.theta_cov.cols() == prediction.theta_mean.size()) {
    json cov = json::array();
    for (Eigen::Index r = 0; r < prediction.theta_cov.rows(); ++r) {
      json row = json::array();
      for (Eigen::Index c = 0; c < prediction.theta_cov.cols(); ++c) row.push_back(prediction.theta_cov(r, c));
      cov.push_back(std::move(row));
    }
    j["theta_cov"] = std::move(cov);
  }
  if (!prediction.solver.status) {
    j["solver"] = nullptr;
  } else {
    j["solver"] = {{"status", SolveStatusName(*prediction.solver.status)},
                   {"iterations", prediction.solver.iterations},
                   {"residual", prediction.solver.residual},
                   {"message", prediction.solver.message}};
  }
  j["wall_time_s"] = prediction.wall_time_s;
  line_ = Dump(j);
  Write(line_);
}

void OutputWriter::Skipped(std::int64_t step, double time, std::string_view reason) {
  line_ = Dump(json{{"step", step}, {"t", time}, {"skipped", std::string(reason)}});
  Write(line_);
}

void OutputWriter::Error(std::int64_t step, double time, std::string_view message) {
  line_ = Dump(json{{"step", step}, {"t", time}, {"error", std::string(message)}});
  Write(line_);
}

}  // namespace atom::bridge
