#include "atom/types.h"

namespace atom {

std::string_view AgentKindName(AgentKind kind) {
  switch (kind) {
    case AgentKind::kRobot:
      return "robot";
    case AgentKind::kHuman:
      return "human";
  }
  return "unknown";
}

}  // namespace atom
