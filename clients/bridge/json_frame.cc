// ParseJsonFrame: nlohmann_json parse + field-by-field validation of the schema in json_frame.h.
#include "clients/bridge/json_frame.h"

#include <cmath>
#include <cstdint>
#include <string>
#include <unordered_set>

#include <nlohmann/json.hpp>

#include "absl/strings/str_cat.h"

namespace atom::bridge {
namespace {

using nlohmann::json;

absl::Status Bad(const std::string& where, const std::string& what) {
  return absl::InvalidArgumentError(absl::StrCat(where, where.empty() ? "" : ": ", what));
}

// nlohmann's message quotes the offending token whole (a 400-digit number, a megabyte string).
std::string Brief(std::string_view message) {
  constexpr std::size_t kMaxMessage = 160;
  if (message.size() <= kMaxMessage) return std::string(message);
  return std::string(message.substr(0, kMaxMessage)) + "...";
}

// A value as it appeared, cut to a readable length (a line may hold megabytes); invalid UTF-8
// cannot occur (the parser refuses it) but would be replaced rather than thrown on.
std::string Shown(const json& value) {
  constexpr std::size_t kMaxShown = 60;
  std::string text = value.dump(-1, ' ', false, json::error_handler_t::replace);
  if (text.size() > kMaxShown) text = absl::StrCat(text.substr(0, kMaxShown), "...");
  return text;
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
  if (!it->is_number()) return Bad(where, absl::StrCat("'", key, "' is not a number: ", Shown(*it)));
  const double v = it->get<double>();
  if (!std::isfinite(v)) return Bad(where, absl::StrCat("'", key, "' is not finite"));
  *out = v;
  return absl::OkStatus();
}

// The schema checks; nlohmann exceptions (parse errors, out-of-range numbers) are left to the caller.
absl::StatusOr<SourceFrame> ParseJsonFrameOrThrow(std::string_view line, std::optional<double> previous_time) {
  const json j = json::parse(line);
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
  std::unordered_set<std::int64_t> ids;  // a set, not a scan: a tracker may see a crowd
  for (std::size_t i = 0; i < agents->size(); ++i) {
    const json& a = (*agents)[i];
    const std::string where = absl::StrCat("agents[", i, "]");
    if (!a.is_object()) return Bad(where, "not an object {\"id\":..,\"x\":..,\"y\":..}");
    std::optional<double> id, x, y, vx, vy;
    if (absl::Status s = GetNumber(a, "id", where, true, &id); !s.ok()) return s;
    // 2^53: every integer below it is exact in a double.
    if (std::floor(*id) != *id || std::abs(*id) >= 9007199254740992.0) {
      return Bad(where, absl::StrCat("'id' ", Shown(a.at("id")), " is not an integer"));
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
    if (!ids.insert(agent.id).second) {
      return Bad(where, absl::StrCat("id ", agent.id, " appears twice in the frame"));
    }
    agent.position = Vec2(*x, *y);
    if (vx.has_value()) agent.velocity = Vec2(*vx, *vy);
    frame.agents.push_back(agent);
  }
  return frame;
}

}  // namespace

absl::StatusOr<SourceFrame> ParseJsonFrame(std::string_view line, std::optional<double> previous_time) {
  // nlohmann's lexer takes a NUL byte for the end of the input: what follows it would be ignored.
  if (line.find('\0') != std::string_view::npos) return Bad("", "contains a NUL byte");
  // Every nlohmann exception, not only parse_error: a number beyond double's range (1e400) is
  // out_of_range.406, and nothing of a bad line may escape as an exception.
  try {
    return ParseJsonFrameOrThrow(line, previous_time);
  } catch (const json::out_of_range& e) {
    return Bad("", absl::StrCat("a number is out of range (", Brief(e.what()), ")"));
  } catch (const json::parse_error& e) {
    return Bad("", absl::StrCat("not JSON (", Brief(e.what()), ")"));
  } catch (const json::exception& e) {
    return Bad("", absl::StrCat("unreadable JSON (", Brief(e.what()), ")"));
  }
}

}  // namespace atom::bridge
