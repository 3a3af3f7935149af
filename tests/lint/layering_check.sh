#!/usr/bin/env bash
# The layering rules of the README's Layout section, checked on the #include lines:
#   atom/          no Box2D, gRPC, protobuf or generated header, nothing of env/, server/, clients/
#   env/           no gRPC, nothing of server/ or clients/
#   proto/convert/ no gRPC or Box2D, nothing of server/ or clients/
#   server/        nothing of clients/
# Exit 1 naming each offending line.
#
#   tests/lint/layering_check.sh SOURCE_DIR
set -euo pipefail
cd "$1"
status=0
forbid() {  # forbid FOLDER REGEX WHAT
  local hits
  hits=$(grep -rnE --include='*.cc' --include='*.h' "^#include [<\"]($2)" "$1" || true)
  if [[ -n $hits ]]; then
    echo "layering_check: $1 must not include $3:" >&2
    printf '  %s\n' "$hits" >&2
    status=1
  fi
}
forbid atom 'box2d/|grpc|google/protobuf/|atom/v1/|env/|server/|clients/' 'Box2D, gRPC, protobuf or another layer'
forbid env 'grpc|server/|clients/' 'gRPC, server/ or clients/'
forbid proto/convert 'grpc|box2d/|server/|clients/' 'gRPC, Box2D, server/ or clients/'
forbid server 'clients/' 'clients/'
[[ $status -eq 0 ]] && echo "layering_check: atom, env, proto/convert and server keep their layers"
exit $status
