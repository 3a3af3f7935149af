// atom-bridge's diagnostics: one human-readable line per message on stderr, prefixed
// "atom-bridge: ". Safe to call from the reader thread and the main thread at once (a line is
// never interleaved with another). stdout (or --out) carries only the JSON lines of output.h.
#pragma once

#include <string_view>

namespace atom::bridge {

void LogLine(std::string_view message);

}  // namespace atom::bridge
