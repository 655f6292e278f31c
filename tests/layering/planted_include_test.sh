#!/usr/bin/env bash
# The layering check itself: on a copy of the sources, an include planted against each of four rules
# (core/ of server/, the cell of db/, the CLI of core/, the model's mapping of the action planner) must
# fail it, each breach named on its own line; the copy as it is must pass.
# Usage: planted_include_test.sh SOURCE_DIR
set -euo pipefail
source_dir="${1:?usage: planted_include_test.sh SOURCE_DIR}"
copy=$(mktemp -d)
trap 'rm -rf "$copy"' EXIT
mkdir -p "$copy/scripts"
cp "$source_dir/scripts/check_layering" "$copy/scripts/"
tar -C "$source_dir" --exclude=node_modules -cf - core db proto/convert server client | tar -C "$copy" -xf -
"$copy/scripts/check_layering" "$copy" >/dev/null || { echo "FAIL: the unchanged copy does not pass"; exit 1; }

echo '#include "server/planner_service.h"' >>"$copy/core/model/scene.h"
echo '#include "db/scene_store.h"' >>"$copy/client/cell/simulated_cell.cc"
echo '#include "core/model/scene.h"' >>"$copy/client/plan_commands.cc"
echo '#include "core/action/action_planner.h"' >>"$copy/proto/convert/scene_convert.cc"
if out=$("$copy/scripts/check_layering" "$copy"); then
  echo "FAIL: four planted includes passed the layering check"
  exit 1
fi
status=0
for breach in 'core/model/scene.h: #include "server/planner_service.h"' \
              'client/cell/simulated_cell.cc: #include "db/scene_store.h"' \
              'client/plan_commands.cc: #include "core/model/scene.h"' \
              'proto/convert/scene_convert.cc: #include "core/action/action_planner.h"'; do
  grep -qF "$breach" <<<"$out" || { echo "FAIL: not named: $breach"; status=1; }
done
grep -q '^layering: 4 include(s) against' <<<"$out" || { echo "FAIL: not counted as 4:"; echo "$out"; status=1; }
[ $status -eq 0 ] && echo "the layering check fails on each planted include and names it"
exit $status
