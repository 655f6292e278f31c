#!/usr/bin/env bash
# Runs the libFuzzer target a bounded number of inputs from a seed corpus of the shipped scenes and models
# (byte 0 chooses: 0 a scene, 1 a process model). Usage: run_json_fuzzer.sh FUZZER SOURCE_DIR [RUNS]
set -euo pipefail
fuzzer="$(realpath "$1")"
source_dir="$(realpath "$2")"
runs="${3:-20000}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
mkdir -p "$work/corpus"
for scene in "$source_dir"/data/scenes/*.json; do
  { printf '\x00'; cat "$scene"; } > "$work/corpus/scene-$(basename "$scene")"
done
for model in "$source_dir"/data/models/*.json; do
  { printf '\x01'; cat "$model"; } > "$work/corpus/model-$(basename "$model")"
done
# -seed fixes the run; -max_len covers the largest shipped file; a crash or a broken promise fails.
cd "$work"
exec "$fuzzer" -seed=2026 -runs="$runs" -max_len=131072 -timeout=30 -rss_limit_mb=4096 -print_final_stats=1 corpus
