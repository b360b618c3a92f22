#!/usr/bin/env bash
# The embeddable core as another project uses it: `cmake --install` of this build folder into
# a temporary prefix, then tests/sdk/consumer configured with find_package(akfilc) against that
# prefix only, built, and run (ten learned trials must track ten times better than the first).
#   sdk_test.sh SOURCE_DIR BUILD_DIR
set -euo pipefail
src=$1 build=$2
work=$(mktemp -d "${TEST_TMPDIR:-/tmp}/akfilc-sdk.XXXXXX")
trap 'rm -rf "$work"' EXIT
cmake --install "$build" --prefix "$work/prefix" --component development >"$work/install.log"
for f in include/akfilc/learning/trial_learning.hpp lib/cmake/akfilc/akfilcConfig.cmake; do
  found=$(find "$work/prefix" -path "*/${f#*/}" | head -1)
  [[ -n "$found" ]] || { echo "sdk_test: $f not installed under $work/prefix" >&2; exit 1; }
done
if find "$work/prefix" -path '*/include/akfilc/daemon*' | grep -q .; then
  echo "sdk_test: the daemon's headers were installed with the core" >&2
  exit 1
fi
cmake -S "$src/tests/sdk/consumer" -B "$work/build" -DCMAKE_PREFIX_PATH="$work/prefix" \
  -DCMAKE_BUILD_TYPE=Release >"$work/configure.log" 2>&1 ||
  { cat "$work/configure.log" >&2; exit 1; }
cmake --build "$work/build" >"$work/build.log" 2>&1 || { cat "$work/build.log" >&2; exit 1; }
"$work/build/learn_ten_trials"
