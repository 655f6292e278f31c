#!/usr/bin/env bash
# The API stays wire-compatible (buf breaking, FILE rules of proto/buf.yaml): the working tree's protos
# against the last two commits' (uncommitted changes and the latest commit) and the first commit's, v1 as
# first published. A field or value
# that goes away is deprecated, never renumbered or removed.
# Usage: tests/clients/buf_breaking.sh BUF REPO_ROOT
set -euo pipefail
buf=$(realpath -- "$1")
cd "$2"
if ! git rev-parse --git-dir >/dev/null 2>&1; then
  echo "buf_breaking: $2 is not a git checkout: no earlier protos to compare with" >&2
  exit 77  # CTest: skipped, not passed
fi
baselines=("$(git rev-list --max-parents=0 HEAD | tail -n 1)")
baselines+=("$(git rev-parse HEAD)")
if git rev-parse -q --verify HEAD~1 >/dev/null; then baselines+=("$(git rev-parse HEAD~1)"); fi
for ref in "${baselines[@]}"; do
  echo "buf breaking against $ref"
  "$buf" breaking proto --against ".git#ref=$ref,subdir=proto"
done
