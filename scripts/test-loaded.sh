#!/usr/bin/env bash
# The suite's timing-sensitive tests with the machine loaded: stress-ng keeps every core busy
# (one CPU hog per core, at normal priority) while ctest runs the on-board side's tests of a
# build tree, as many at once as there are cores. Every time bound in them follows from a
# configured period with a margin (docs/georefd.md, "Tests"); this is how that is checked.
# Usage: scripts/test-loaded.sh [BUILD_DIR]   (default build/debug; build it first)
#        GEOREF_LOADED_LABELS='daemon|player' scripts/test-loaded.sh
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build/debug}
labels=${GEOREF_LOADED_LABELS:-core|decode|firmware|hal|daemon|player|sim|tools|replay|sample}
[ -f "${build}/CTestTestfile.cmake" ] || { echo "test-loaded: ${build}: not a build tree" >&2; exit 2; }
command -v stress-ng >/dev/null || { echo "test-loaded: stress-ng missing (scripts/install-deps.sh)" >&2; exit 2; }
cores=$(nproc)
stress-ng --cpu "${cores}" --timeout 3h --quiet &
load=$!
trap 'kill "${load}" 2>/dev/null || true' EXIT
echo "test-loaded: ${cores} CPU hogs (stress-ng pid ${load}); ctest -L '${labels}' -j ${cores}"
ctest --test-dir "${build}" -L "${labels}" -j "${cores}" --output-on-failure
