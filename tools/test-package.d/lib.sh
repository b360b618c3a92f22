# Sourced by tools/test-package and the scripts it runs in the VM: how a check reports.

fail() {
  echo "test-package: FAIL: $*" >&2
  exit 1
}
# check NAME COMMAND...: runs COMMAND, prints "ok NAME", or its output and fails naming NAME.
check() {
  local name=$1 out
  shift
  if out=$("$@" 2>&1); then
    echo "  ok    $name"
  else
    [[ -z $out ]] || printf '%s\n' "$out" >&2
    fail "$name"
  fi
}
now() { date +%s.%N; }
declare -a timings=()
# record LABEL T0 T1: a line of the closing table, T1 - T0 seconds.
record() {
  timings+=("$(awk -v a="$2" -v b="$3" -v l="$1" 'BEGIN { printf "  %-44s %7.1f s", l, b - a }')")
}
# timed LABEL COMMAND...: runs COMMAND and records how long it took for the closing table.
timed() {
  local label=$1 t0 rc=0
  shift
  t0=$(now)
  "$@" || rc=$?
  record "$label" "$t0" "$(now)"
  return "$rc"
}
# since LABEL: records the time since the previous since (or since lib.sh was read) as LABEL.
since_t=$(now)
since() {
  local t
  t=$(now)
  record "$1" "$since_t" "$t"
  since_t=$t
}
# show_fail LOG WHAT: the end of LOG, then fail naming WHAT.
show_fail() {
  tail -n 40 "$1" >&2
  fail "$2"
}
# wait_for SECONDS COMMAND...: polls COMMAND every 0.2 s until it succeeds; 1 after SECONDS.
wait_for() {
  local limit=$1 t0=$SECONDS
  shift
  until "$@" >/dev/null 2>&1; do
    ((SECONDS - t0 < limit)) || return 1
    sleep 0.2
  done
}
print_timings() {
  echo "test-package: durations$1"
  printf '%s\n' "${timings[@]}"
}
