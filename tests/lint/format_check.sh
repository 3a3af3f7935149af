#!/usr/bin/env bash
# The format check of ./run test: every C++ source under the project's code folders must be what
# clang-format makes of it with the repository's .clang-format.
#
#   tests/lint/format_check.sh SOURCE_DIR          check (exit 1 naming the files that differ)
#   tests/lint/format_check.sh SOURCE_DIR --fix    rewrite them instead (./run format)
set -euo pipefail
cd "$1"
fix=${2:-}
if ! command -v clang-format >/dev/null; then
  echo "format_check: clang-format is not installed (deploy/install-deps.sh lint installs it)" >&2
  exit 1
fi
mapfile -d '' files < <(find atom env server clients tests bench proto -type f \( -name '*.cc' -o -name '*.h' \) -print0 | sort -z)
if [[ $fix == --fix ]]; then
  clang-format --style=file -i "${files[@]}"
  exit 0
fi
bad=()
for f in "${files[@]}"; do
  clang-format --style=file --dry-run --Werror "$f" >/dev/null 2>&1 || bad+=("$f")
done
if [[ ${#bad[@]} -gt 0 ]]; then
  echo "format_check: ${#bad[@]} of ${#files[@]} files are not clang-formatted (run ./run format):" >&2
  printf '  %s\n' "${bad[@]}" >&2
  clang-format --style=file --dry-run "${bad[0]}" 2>&1 | head -20 >&2
  exit 1
fi
echo "format_check: ${#files[@]} files formatted"
