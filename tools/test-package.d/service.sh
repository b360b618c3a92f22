# Sourced by tools/test-package.d/in-vm: the installed akf-ilcd.service under the VM's systemd
# (PID 1), against akf-ilc-drive-sim on vcan0, checking what the unit promises: a configuration
# the daemon refuses (exit 2) is not restarted; READY=1 and STATUS= reach systemd; the hardening
# leaves it CAN, DDS, SCHED_FIFO and locked memory; a stalled loop is killed by the watchdog,
# restarted, and resumes its learned state; `systemctl stop` ends it cleanly, the state on disk.
# It leaves akf-ilcd running, for dpkg -r, and $sim.

svc=akf-ilcd.service
sim=akf-ilc-drive-sim.service
prop() { systemctl show -P "$1" "$svc"; }
# has PROPERTY VALUE: the unit's property is VALUE (for wait_for and check).
has() {
  local v
  v=$(prop "$1")
  [[ $v == "$2" ]] || { echo "$svc: $1=$v, expected $2" >&2; return 1; }
}
journal_has() { journalctl -u "$svc" -o cat --no-pager | grep -qF -- "$1"; }
journal_has_re() { journalctl -u "$svc" -o cat --no-pager | grep -Eq -- "$1"; }
journal_lacks() { ! journalctl -u "$svc" -o cat --no-pager | grep -iF -- "$1" >&2; }
# On a failure the unit's journal says why better than a property does.
service_fail() {
  systemctl status --no-pager "$svc" >&2 || true
  journalctl -u "$svc" -u "$sim" -o short-monotonic --no-pager | tail -n 40 >&2
  fail "$1"
}
# scheck NAME COMMAND...: check, with the unit's status and journal when it fails.
scheck() {
  local name=$1
  shift
  if "$@" >/dev/null 2>"$build/service-check.log"; then
    echo "  ok    $name"
  else
    cat "$build/service-check.log" >&2
    service_fail "$name"
  fi
}

# The hardware example with the values of the simulated drives (config/vcan.yaml's, which the
# drives of /etc/akf-ilc/drive-sim.yaml have) written in for every MEASURE, on vcan0: what an
# operator does on a real machine (README, "On real hardware").
measured_config() {
  awk '
    /^  - name: / { axis++ }
    /: MEASURE / {
      key = $1; sub(/:$/, "", key)
      v["node", 1] = 1; v["node", 2] = 2
      v["x0", 1] = 0.0; v["x0", 2] = 0.02
      v["numerator", 1] = "[0.000691]"; v["numerator", 2] = "[0.000980]"
      v["denominator", 1] = "[1, -0.9324]"; v["denominator", 2] = "[1, -0.9608]"
      v["position_step", 1] = v["position_step", 2] = "1.0e-6"
      v["u_max", 1] = v["u_max", 2] = 1000
      v["following_error_max", 1] = v["following_error_max", 2] = 0.3
      v["method", 1] = v["method", 2] = 37
      if (!((key, axis) in v)) { print "no value for " key > "/dev/stderr"; exit 1 }
      sub(/MEASURE .*/, v[key, axis])
    }
    /^  interface: can0/ { sub(/can0/, "vcan0") }
    { print }
  ' "$conf"
}
ps_user() { [[ $(ps -o user= -p "$(prop MainPID)") == "$user" ]]; }
# The loop thread: SCHED_FIFO at realtime.priority 80 (ps: class FF).
has_fifo_thread() { ps -L -o cls=,rtprio= -p "$(prop MainPID)" | grep -Eq '^ *FF +80$'; }
memory_locked() {
  local kb
  kb=$(awk '$1 == "VmLck:" { print $2 }' "/proc/$(prop MainPID)/status")
  ((kb > 0)) || { echo "VmLck: $kb kB" >&2; return 1; }
}
# STATUS= comes in a message of its own, maybe just after READY=1: waited for, within 30 s.
status_is() { wait_for 30 has StatusText "$1"; }
ready_again() {
  [[ $(prop NRestarts) == 1 && $(prop ActiveState) == active && $(prop MainPID) != "$1" ]]
}

service_bad_config() {
  echo "test-package: systemctl start $svc, the installed (unmeasured) configuration"
  if systemctl start "$svc" 2>/dev/null; then service_fail "systemctl start fails (exit 2)"; fi
  scheck "the daemon exited 2 (ExecMainStatus)" has ExecMainStatus 2
  scheck "the journal names the unmeasured value" journal_has "axes[0].node: not measured yet"
  # Restart=on-failure would have it in auto-restart now: RestartPreventExitStatus=2 stops that.
  scheck "not restarted: SubState=failed, NRestarts=0" eval 'has SubState failed && has NRestarts 0'
  systemctl reset-failed "$svc"
}

service_start() {
  echo "test-package: $sim on vcan0, the measured configuration, systemctl start $svc"
  systemd-run --quiet --unit="$sim" --property=Type=exec /usr/bin/akf-ilc-drive-sim
  # The drives are up once node 1's heartbeat (0x701, every 0.1 s) is on the bus.
  check "$sim sends heartbeats on vcan0" timeout 60 candump -n 1 vcan0,701:7FF
  measured_config >"$build/akf-ilcd.measured.yaml" || fail "filling in $conf"
  cp "$build/akf-ilcd.measured.yaml" "$conf"
  check "akf-ilcd --check-config accepts the measured $conf" /usr/bin/akf-ilcd --check-config
  # The learned state of the earlier checks (default.yaml) is not this machine's: start fresh.
  find "$state_dir" -mindepth 1 -delete
  # Type=notify: start returns once READY=1 arrived (the drives in Operation enabled over CAN).
  timed "systemctl start (bring-up to READY=1)" systemctl start "$svc" ||
    service_fail "systemctl start $svc: READY=1"
  echo "  ok    systemctl start returned: READY=1 reached systemd"
  scheck "active (running)" eval 'has ActiveState active && has SubState running'
  scheck "STATUS= reached systemd" status_is "drives enabled, at trial 0"
  scheck "runs as $user" ps_user
  scheck "loop thread SCHED_FIFO 80 (ps -L)" has_fifo_thread
  scheck "journal: loop thread: SCHED_FIFO priority 80" journal_has "SCHED_FIFO priority 80"
  scheck "journal: nothing refused (SCHED_FIFO, mlockall, CPU affinity)" journal_lacks "refused"
  scheck "memory locked (VmLck > 0)" memory_locked
}

# run_trials N NEXT: `akf-ilc-ctl start N` over DDS, then wait for the daemon's "state Finished
# (trial NEXT)" (STATUS= then says either that or the last trial's line, whichever came last).
# A trial the VM's stalls spoil is not learned from but still counted and persisted.
run_trials() {
  scheck "akf-ilc-ctl start $1: the command over DDS is accepted" \
    akf-ilc-ctl --timeout 30 start "$1"
  timed "$1 trial(s) on the simulated drives" \
    wait_for 240 journal_has "state Finished (trial $2)" ||
    service_fail "journal: state Finished (trial $2)"
  echo "  ok    journal: state Finished (trial $2)"
}

service_watchdog() {
  local old
  old=$(prop MainPID)
  echo "test-package: SIGSTOP to akf-ilcd ($old): the watchdog (WatchdogSec=2s)"
  kill -STOP "$old"
  timed "watchdog kill, restart, READY=1 again" wait_for 120 ready_again "$old" ||
    service_fail "killed by the watchdog and restarted (NRestarts=1, active)"
  echo "  ok    killed, restarted: NRestarts=1, active, a new main PID"
  scheck "journal: systemd's watchdog timeout" journal_has "Watchdog timeout"
  scheck "journal: resuming from the state file at trial 2" \
    journal_has_re "resuming from $state_dir/.* at trial 2$"
  scheck "STATUS= drives enabled, at trial 2" status_is "drives enabled, at trial 2"
}

service_stop() {
  echo "test-package: systemctl stop $svc"
  timed "systemctl stop" systemctl stop "$svc" || service_fail "systemctl stop $svc"
  scheck "stopped cleanly: Result=success, exit 0" \
    eval 'has ActiveState inactive && has Result success && has ExecMainStatus 0'
  scheck "journal: the learned state saved, resuming at trial 3" \
    journal_has "the state on disk resumes at trial 3"
  scheck "the state file in $state_dir is $user's" \
    test -n "$(find "$state_dir" -type f -user "$user")"
}

# Running again for dpkg -r, whose prerm must stop it (in-vm checks that).
service_start_again() {
  echo "test-package: systemctl start $svc again, for dpkg -r"
  timed "systemctl start (again)" systemctl start "$svc" || service_fail "systemctl start $svc"
  scheck "STATUS= drives enabled, at trial 3" status_is "drives enabled, at trial 3"
}

service_checks() {
  service_bad_config
  service_start
  run_trials 2 2
  service_watchdog
  run_trials 1 3
  service_stop
  service_start_again
}
