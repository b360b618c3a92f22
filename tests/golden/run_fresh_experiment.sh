#!/usr/bin/env bash
# tools/run-experiment from a fresh clone of the commit under test (its own build folder, one
# seed for the library table): it must finish, draw the q sweep (the Fig. 3 analogue) and write
# the library table into the clone's README.
#   run_fresh_experiment.sh SOURCE WORKDIR
set -euo pipefail
source=$1
work=$2
rm -rf "$work"
git clone --quiet --no-checkout "$source" "$work/clone"
git -C "$work/clone" checkout --quiet "$(git -C "$source" rev-parse HEAD)"
AKFILC_BUILD_DIR="$work/build" AKFILC_OUT="$work/out" AKFILC_SEEDS=1 \
  "$work/clone/tools/run-experiment" > "$work/run.log" 2>&1 || { tail -40 "$work/run.log"; exit 1; }
for f in paper/fig4_mae.png repetitive/fig4_mae.png sweep/fig3_sweep.png library/table.md; do
  [[ -s "$work/out/$f" ]] || { echo "run-experiment wrote no $f"; tail -40 "$work/run.log"; exit 1; }
done
grep -q '| `second-order` |' "$work/clone/README.md" ||
  { echo "the README's table was not written"; exit 1; }
echo "run-experiment from a fresh clone: done"
