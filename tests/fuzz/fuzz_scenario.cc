// libFuzzer target: the scenario loader. Each input is read twice, as protobuf text
// (env::ParseScenarioText, the CreateEnv.scenario_text path) and as a serialised
// atom.v1.Scenario (env::ScenarioFromProto, the scenario_message path); an accepted scenario
// is built, reset and stepped. Seeds: tests/fuzz/corpus/scenario (the built-in scenarios in
// both forms).
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "atom/v1/scenario.pb.h"
#include "env/scenario_loader.h"
#include "tests/fuzz/fuzz_common.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  atom::fuzz::QuietProtobuf();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  absl::StatusOr<atom::env::ScenarioSpec> from_text = atom::env::ParseScenarioText(bytes, "fuzz");
  if (from_text.ok()) atom::fuzz::Exercise(*std::move(from_text), std::uint64_t{1});

  atom::v1::Scenario proto;
  if (proto.ParseFromArray(data, static_cast<int>(size))) {
    absl::StatusOr<atom::env::ScenarioSpec> from_proto = atom::env::ScenarioFromProto(proto, "fuzz");
    if (from_proto.ok()) atom::fuzz::Exercise(*std::move(from_proto), std::nullopt);
  }
  return 0;
}
