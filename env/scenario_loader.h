// Loading scenarios: protobuf text format (proto/atom/v1/scenario.proto) → validated
// ScenarioSpec. The proto is converted to plain structs here; nothing after the loader sees it.
//
// Built-in scenarios are the files env/scenarios/*.textproto (each named by its file's stem),
// embedded into the library at build time, so binaries work from any directory; a binary may
// add more with atom_embed_scenarios (env/CMakeLists.txt: the tests add their fixtures). Every
// list of the built-in set (ListScenarios, atom-bench --scenario all and --list-scenarios, the
// Python client's Gymnasium ids) comes from BuiltinScenarioNames.
//
// Errors are InvalidArgument (NotFound for a missing file / unknown name) with a message
//   "<source>:<line>:<column>: <reason>"                 syntax errors, unknown fields
//   "<source>:<line>:<column>: <field path>: <reason>"   semantic errors, located at the field
//                                                        (or its closest enclosing field that
//                                                        appears in the text)
// with 1-based line and column; <source> is the file path or "builtin:<name>". Size limits
// (atom::kMaxAgents and the limits of env/scenario.h) are checked on the parsed message before
// anything is converted, so refusing an oversized scenario costs time and memory linear in its
// size; their errors carry no position ("<source>: agents: 17 agents; at most 16 are
// supported"), and the conversion stops at the first error it finds.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "env/scenario.h"

namespace atom::v1 {
class Scenario;
}

namespace atom::env {

// The built-in scenarios' names in listing order: by their files' list_order (scenario.proto;
// the paper's exchange, corridor, doorway), then the others by name.
std::vector<std::string> BuiltinScenarioNames();
// The embedded text of a built-in scenario, or NotFound naming the built-in ones.
absl::StatusOr<std::string_view> BuiltinScenarioText(std::string_view name);
// The planner parameters a built-in scenario is tuned for (its ScenarioSpec::planner: the
// library defaults with the file's `planner` overrides), or NotFound naming the built-in ones.
// Parsed once per name.
absl::StatusOr<SamplingMpcParams> BuiltinPlannerParams(std::string_view name);

// A built-in name, or else a path to a .textproto file.
absl::StatusOr<ScenarioSpec> LoadScenario(std::string_view name_or_path);
absl::StatusOr<ScenarioSpec> LoadScenarioFile(const std::string& path);
// Parses text (source names it in messages).
absl::StatusOr<ScenarioSpec> ParseScenarioText(std::string_view text, std::string_view source);
// Converts and validates a message (e.g. an inline scenario received over RPC); errors name
// the field path, no line numbers.
absl::StatusOr<ScenarioSpec> ScenarioFromProto(const atom::v1::Scenario& proto, std::string_view source = "scenario");

}  // namespace atom::env
