#!/usr/bin/env bash
# run_fuzz.sh FUZZER SEED_CORPUS WORK_DIR SECONDS [libFuzzer flags...]
# Runs a libFuzzer target for SECONDS over a scratch copy of the committed seed corpus (in
# WORK_DIR/corpus; new inputs stay there, never in the repository). A crash, leak, sanitizer
# report or timeout leaves its reproducer in WORK_DIR/artifacts and fails (non-zero exit).
# Replay one input: FUZZER path/to/input.
set -euo pipefail
fuzzer=$1 seeds=$2 work=$3 seconds=$4
shift 4
mkdir -p "$work/corpus" "$work/artifacts"
cp -n "$seeds"/* "$work/corpus/" 2>/dev/null || true
exec "$fuzzer" "$work/corpus" -max_total_time="$seconds" -timeout=25 -rss_limit_mb=2560 \
  -print_final_stats=1 -artifact_prefix="$work/artifacts/" "$@"
