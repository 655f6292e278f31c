#!/usr/bin/env bash
# Installs the build into a temporary prefix and runs the installed tandem-server and tandem from a
# directory outside the source and build trees: health, import of a shipped scene, a process plan, a
# robot action plan and the simulated cell executing the mosaic. The server must load the robot from the installed share/tandem, nowhere else.
# Usage: installed_tree_test.sh BUILD_DIR
set -euo pipefail
build_dir=$(cd "$1" && pwd)
work=$(mktemp -d)
server_pid=""
cleanup() {
  [ -n "$server_pid" ] && kill -9 "$server_pid" 2>/dev/null || true
  rm -rf "$work"
}
trap cleanup EXIT
# wait_for_port PID PORT_FILE LOG WHAT: waits up to 10 s for the process to write its port file.
wait_for_port() {
  for _ in $(seq 1 100); do
    [ -s "$2" ] && return 0
    kill -0 "$1" 2>/dev/null || { cat "$3"; echo "FAIL: $4 exited"; exit 1; }
    sleep 0.1
  done
  cat "$3"
  echo "FAIL: $4 wrote no port file"
  exit 1
}

prefix="$work/prefix"
cmake --install "$build_dir" --prefix "$prefix" >"$work/install.log"
mkdir "$work/run"
cd "$work/run"

"$prefix/bin/tandem-server" --listen 127.0.0.1:0 --port-file "$work/port" --db "$work/db/tandem.db" \
  >"$work/server.log" 2>&1 &
server_pid=$!
wait_for_port "$server_pid" "$work/port" "$work/server.log" "the installed server"
cli=("$prefix/bin/tandem" --server "127.0.0.1:$(cat "$work/port")" --timeout 60)

"${cli[@]}" health || { cat "$work/server.log"; echo "FAIL: the installed server is not healthy"; exit 1; }
grep -q "from $prefix/share/tandem/robot/ur5_track.urdf" "$work/server.log" ||
  { cat "$work/server.log"; echo "FAIL: the robot was not loaded from the installed tree"; exit 1; }
"${cli[@]}" scene import "$prefix/share/tandem/scenes/mosaic-9.json" ||
  { cat "$work/server.log"; echo "FAIL: import"; exit 1; }
"${cli[@]}" plan process --mosaic mosaic-9 --budget 1s >"$work/process.txt"
grep -q "makespan" "$work/process.txt" || { cat "$work/process.txt"; echo "FAIL: no process plan"; exit 1; }
"${cli[@]}" plan action --object color=blue --slot B2 --budget 1s --seed 1 >"$work/action.txt"
grep -q "place" "$work/action.txt" || { cat "$work/action.txt"; echo "FAIL: no action plan"; exit 1; }
# The installed simulated cell finds the installed robot and executes the mosaic to its end.
"$prefix/bin/tandem-cell" --server "127.0.0.1:$(cat "$work/port")" --seed 1 >"$work/cell.txt" ||
  { cat "$work/cell.txt"; echo "FAIL: the installed tandem-cell did not complete the mosaic"; exit 1; }
grep -q "SUCCEEDED" "$work/cell.txt" || { cat "$work/cell.txt"; echo "FAIL: no successful execution"; exit 1; }

# The installed tandem-web serves the installed page (share/tandem-web) and bridges to the installed server.
"$prefix/bin/tandem-web" --server "127.0.0.1:$(cat "$work/port")" --listen 127.0.0.1:0 --port-file "$work/web-port" \
  >"$work/web.log" 2>&1 &
web_pid=$!
wait_for_port "$web_pid" "$work/web-port" "$work/web.log" "the installed tandem-web"
web="http://127.0.0.1:$(cat "$work/web-port")"
curl -fsS "$web/worker/human" -o "$work/worker.html" || { cat "$work/web.log"; echo "FAIL: no worker screen"; exit 1; }
cmp -s "$work/worker.html" "$prefix/share/tandem-web/worker.html" ||
  { echo "FAIL: the worker screen is not the installed page"; exit 1; }
script=$(grep -o 'assets/[a-z_]*\.js' "$prefix/share/tandem-web/index.html" | head -n 1)
curl -fsS "$web/$script" -o /dev/null || { echo "FAIL: $script is not served"; exit 1; }
curl -fsS -X POST -H 'Content-Type: application/json' -d '{}' "$web/api/tandem.v1.SceneService/GetScene" |
  grep -q '"name":"mosaic-9"' || { echo "FAIL: tandem-web does not bridge to the server"; exit 1; }
kill -TERM "$web_pid"
wait "$web_pid" || { echo "FAIL: tandem-web did not exit 0 on SIGTERM"; exit 1; }

kill -TERM "$server_pid"
status=0
wait "$server_pid" || status=$?
server_pid=""
[ "$status" -eq 0 ] || { cat "$work/server.log"; echo "FAIL: SIGTERM exit status $status"; exit 1; }
echo "installed tree: 1 passed, 0 failed"
