#!/usr/bin/env bash
# The one entry point of every benchmark: builds what it needs, runs benchmark NAME, writes
# bench/results/NAME.json (medians over repetitions) and bench/results/NAME.md, and prints the table.
# --quick runs fewer repetitions (same JSON shape).
# Usage: bench/run.sh NAME [--quick]      Benchmarks: the NAME_bench targets in bench/CMakeLists.txt.
set -euo pipefail
cd "$(dirname "$0")/.."
name="${1:-}"
quick=0
[ "${2:-}" = "--quick" ] && quick=1
# The simulated cell's experiments (bench/cell_experiments.py) and the NAME_bench targets.
cell_experiments="tamp robustness online_vs_precomputed estimation"
available="$cell_experiments service_trust $(sed -n 's/^add_executable(\([a-z_]*\)_bench .*/\1/p' bench/CMakeLists.txt | tr '\n' ' ')"
if [ -z "$name" ] || ! grep -qw "$name" <<<"$available"; then
  echo "usage: bench/run.sh NAME [--quick]; NAME one of: $available" >&2
  exit 2
fi

scripts/setup --no-build
[ -f build/build.ninja ] || cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo
mkdir -p bench/results
if [ "$name" = service_trust ]; then
  cmake --build build --target tandem-server tandem tandem-cell
  /usr/bin/python3 bench/service_trust.py --out "bench/results/$name.json" --markdown "bench/results/$name.md" \
    $( ((quick)) && echo --quick)
  exit 0
fi
if grep -qw "$name" <<<"$cell_experiments"; then
  cmake --build build --target tandem-server tandem tandem-cell
  /usr/bin/python3 bench/cell_experiments.py "$name" --out "bench/results/$name.json" --markdown "bench/results/$name.md" \
    $( ((quick)) && echo --quick)
  cat "bench/results/$name.md"
  exit 0
fi
cmake --build build --target "${name}_bench"

mkdir -p bench/results
# Drivers write the benchmark's own JSON shape; the others are Google Benchmark binaries summarized here.
drivers="task_planning action_planning execution"
if grep -qw "$name" <<<"$drivers"; then
  "build/bench/${name}_bench" --data data --out "bench/results/$name.json" --markdown "bench/results/$name.md" \
    $( ((quick)) && echo --quick)
  # The commit the figures were measured at, in both files.
  /usr/bin/python3 - "bench/results/$name.json" "bench/results/$name.md" "$(git rev-parse --short HEAD)" <<'PY'
import json, sys
out, markdown, commit = sys.argv[1:]
with open(out) as f:
    result = json.load(f)
result["commit"] = commit
with open(out, "w") as f:
    json.dump(result, f, indent=2)
    f.write("\n")
with open(markdown) as f:
    text = f.read()
with open(markdown, "w") as f:
    f.write(f"Measured at commit {commit}.\n\n" + text)
PY
  cat "bench/results/$name.md"
  exit 0
fi
repetitions=10
((quick)) && repetitions=3
raw=$(mktemp)
trap 'rm -f "$raw"' EXIT
"build/bench/${name}_bench" --benchmark_repetitions="$repetitions" --benchmark_report_aggregates_only=true \
  --benchmark_format=console --benchmark_out_format=json --benchmark_out="$raw" >&2
/usr/bin/python3 bench/summarize.py "$name" "$raw" "bench/results/$name.json" "bench/results/$name.md" \
  --repetitions "$repetitions" $( ((quick)) && echo --quick)
cat "bench/results/$name.md"
