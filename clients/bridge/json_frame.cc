// ParseJsonFrame: nlohmann_json parse + field-by-field validation of the schema in json_frame.h.
#include "clients/bridge/json_frame.h"

#include <cmath>
#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include "absl/strings/str_cat.h"

namespace atom::bridge {
namespace {

using nlohmann::json;

absl::Status Bad(const std::string& where, const std::string& what) {
  return absl::InvalidArgumentError(absl::StrCat(where, where.empty() ? "" : ": ", what));
}

// A finite number field `key` of `object`; `required` false: nullopt when absent.
absl::Status GetNumber(const json& object, const char* key, const std::string& where, bool required,
                       std::optional<double>* out) {
  const auto it = object.find(key);
  if (it == object.end()) {
    if (required) return Bad(where, absl::StrCat("missing number '", key, "'"));
    *out = std::nullopt;
    return absl::OkStatus();
  }
  if (!it->is_number()) return Bad(where, absl::StrCat("'", key, "' is not a number: ", it->dump()));
  const double v = it->get<double>();
  if (!std::isfinite(v)) return Bad(where, absl::StrCat("'", key, "' is not finite"));
  *out = v;
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<SourceFrame> ParseJsonFrame(std::string_view line, std::optional<double> previous_time) {
  json j;
  try {
    j = json::parse(line);
  } catch (const json::parse_error& e) {
    return Bad("", absl::StrCat("not JSON (", e.what(), ")"));
  }
  if (!j.is_object()) return Bad("", "not a JSON object {\"t\":..,\"agents\":[..]}");
  SourceFrame frame;
  std::optional<double> t;
  if (absl::Status s = GetNumber(j, "t", "", true, &t); !s.ok()) return s;
  if (previous_time.has_value() && *t <= *previous_time) {
    return Bad("", absl::StrCat("'t' = ", *t, " is not after the previous frame's t = ", *previous_time));
  }
  frame.time = *t;
  const auto agents = j.find("agents");
  if (agents == j.end()) return Bad("", "missing array 'agents'");
  if (!agents->is_array()) return Bad("", "'agents' is not an array");
  frame.agents.reserve(agents->size());
  for (std::size_t i = 0; i < agents->size(); ++i) {
    const json& a = (*agents)[i];
    const std::string where = absl::StrCat("agents[", i, "]");
    if (!a.is_object()) return Bad(where, "not an object {\"id\":..,\"x\":..,\"y\":..}");
    std::optional<double> id, x, y, vx, vy;
    if (absl::Status s = GetNumber(a, "id", where, true, &id); !s.ok()) return s;
    // 2^53: every integer below it is exact in a double.
    if (std::floor(*id) != *id || std::abs(*id) >= 9007199254740992.0) {
      return Bad(where, absl::StrCat("'id' ", a["id"].dump(), " is not an integer"));
    }
    for (auto [key, out] : {std::pair{"x", &x}, {"y", &y}}) {
      if (absl::Status s = GetNumber(a, key, where, true, out); !s.ok()) return s;
    }
    for (auto [key, out] : {std::pair{"vx", &vx}, {"vy", &vy}}) {
      if (absl::Status s = GetNumber(a, key, where, false, out); !s.ok()) return s;
    }
    if (vx.has_value() != vy.has_value()) return Bad(where, "give both 'vx' and 'vy' or neither");
    TrackedAgent agent;
    agent.id = static_cast<std::int64_t>(*id);
    for (const TrackedAgent& other : frame.agents) {
      if (other.id == agent.id) return Bad(where, absl::StrCat("id ", agent.id, " appears twice in the frame"));
    }
    agent.position = Vec2(*x, *y);
    if (vx.has_value()) agent.velocity = Vec2(*vx, *vy);
    frame.agents.push_back(agent);
  }
  return frame;
}

}  // namespace atom::bridge
