#!/usr/bin/env python3
"""The real akf-ilcd as the CANopen master of a drive it did not write, over vcan0.

    daemon_master_test.py SOURCE_DIR AKF_ILCD [--interface vcan0] [--refused-write]

The drive is python-canopen's LocalNode built from the shipped EDS with the CiA 402 peer of
cia402_peer.py (node 5, a first-order plant equal to the configured model). akf-ilcd (one axis,
DDS off, two trials of a short CSV reference) commissions it by SDO, NMT-starts it, takes it
through the power states, runs the trials at 100 Hz and exits. Asserted: akf-ilcd's exit status
and log; every SDO write the peer's SDO server took, in order, with its value, and every read;
the controlwords and the power states they caused; SYNC with consecutive CiA 301 counters, each
preceded by the master's RPDO. With --refused-write the drive aborts the write of 0x6065:
akf-ilcd must stop in Fault commissioning naming node, object and abort code, having started
nothing (no NMT start, no SYNC; RPDOs only to stop). Exit status 77 (skip) without
python-canopen, python-can or vcan0.
"""

import argparse
import math
import os
import re
import subprocess
import sys
import tempfile
import time

import interop_env
from cia402_peer import Cia402Peer, wait_until

NODE = 5
# The drive in cyclic synchronous position (csp): its closed loop from the target position 0x607A
# to 0x6064 has unit static gain, Gx(z) = 0.0676 / (z - 0.9324), and both are in position units.
POLE, GAIN, X0 = 0.9324, 0.0676, 0.0
POSITION_STEP = COMMAND_STEP = 1.0e-6
SAMPLES, TRIALS, PERIOD = 100, 2, 0.01
TIMEOUT = 90.0  # s for the whole run: about 3 s of trials, far below in the VM too

CONFIG = """\
machine_id: interop-python-canopen
state_dir: {state}
axes:
  - name: X
    node: {node}
    mode: csp
    position_step: {position_step}
    u_max: 1.0
    following_error_max: 0.3
    max_step: 0.01
    x0: {x0}
    eds: {eds}
    identity: {{vendor_id: 0x00000A1F, product_code: 0x00000402}}
    sdo:
      - {{index: 0x6065, type: u32, value: 2000}}
      - {{index: 0x6072, type: u16, value: 1500}}
    model: {{numerator: [{gain}], denominator: [1, -{pole}], na: 1, nb: 1, offset: 0.0}}
bus:
  backend: socketcan
  interface: {interface}
  heartbeat_timeout: 0.5
  heartbeat_period: 0.1
  bring_up_timeout: 30.0
  sdo_timeout: 1.0
trial:
  samples: {samples}
  period: {period}
  reference: {reference}
  trials: {trials}
  when_done: exit
realtime:
  lock_memory: false
logging:
  level: info
dds:
  enabled: false
"""


def expected_writes():
    """What akf-ilcd commissions (docs/configuration.md), in its order, as (index, sub, value)."""
    rpdo, tpdo = 0x200 + NODE, 0x180 + NODE
    w = [(0x1400, 1, rpdo | 1 << 31), (0x1400, 2, 1), (0x1600, 0, 0), (0x1600, 1, 0x60400010),
         (0x1600, 2, 0x607A0020), (0x1600, 0, 2), (0x1400, 1, rpdo)]
    w += [(0x1800, 1, tpdo | 1 << 31), (0x1800, 2, 1), (0x1A00, 0, 0), (0x1A00, 1, 0x60410010),
          (0x1A00, 2, 0x60640020), (0x1A00, 3, 0x20010008), (0x1A00, 0, 3), (0x1800, 1, tpdo)]
    w += [(0x1006, 0, 10000), (0x60C2, 1, 1), (0x60C2, 2, -2), (0x1017, 0, 100),
          (0x6065, 0, 2000), (0x6072, 0, 1500), (0x6060, 0, 8)]
    return w


def expected_requests():
    """Every SDO request: reads of 0x1000, the identity and the position unit 0x60A8, each write
    read back, the software position limits 0x607D read before the mode is written, then 0x6061."""
    up, down = 2, 1
    r = [(up, 0x1000, 0)] + [(up, 0x1018, s) for s in range(1, 5)] + [(up, 0x60A8, 0)]
    for index, sub, _ in expected_writes():
        if index == 0x6060:
            r += [(up, 0x607D, 1), (up, 0x607D, 2)]
        r += [(down, index, sub), (up, index, sub)]
    return r + [(up, 0x6061, 0)]


def collapsed(seq):
    """Consecutive repeats as one (an SDO retry after a VM stall is legitimate)."""
    out = []
    for x in seq:
        if not out or out[-1] != x:
            out.append(x)
    return out


def write_files(tmp, source, interface):
    """The reference CSV and akf-ilcd's configuration in tmp; returns the configuration."""
    ref = os.path.join(tmp, "reference.csv")
    with open(ref, "w") as f:
        f.write("x\n")
        for k in range(SAMPLES + 1):  # rows k = 0..N: a 2 mm bump from x0 and back
            f.write(f"{X0 + 0.001 * (1 - math.cos(2 * math.pi * k / SAMPLES)):.9f}\n")
    cfg = os.path.join(tmp, "akf-ilcd.yaml")
    with open(cfg, "w") as f:
        f.write(CONFIG.format(
            state=os.path.join(tmp, "state"), node=NODE, position_step=POSITION_STEP,
            command_step=COMMAND_STEP, x0=X0, gain=GAIN, pole=POLE, interface=interface,
            eds=os.path.join(source, "config", "eds", "akf-ilc-drive-sim.eds"),
            samples=SAMPLES, period=PERIOD, reference=ref, trials=TRIALS))
    return cfg


class Checks:
    def __init__(self):
        self.failures = []

    def equal(self, what, actual, expected):
        if actual != expected:
            self.failures.append(f"{what}:\n  got      {actual}\n  expected {expected}")

    def true(self, what, ok, detail=""):
        if not ok:
            self.failures.append(f"{what} {detail}")


def check_peer(c, peer):
    c.equal("SDO writes the peer's server took (index, sub, value)", peer.writes, expected_writes())
    c.equal("SDO requests on the wire (1 download, 2 upload)", collapsed(peer.requests),
            expected_requests())
    cws = peer.controlwords
    first_home = cws.index(0x1F) if 0x1F in cws else len(cws)
    c.equal("controlwords up to the first homing", [w for w in cws[:first_home] if w != 0x00],
            [0x06, 0x07, 0x0F])
    c.equal("homing edges (controlword 0x1F)", cws.count(0x1F), TRIALS)
    c.equal("homings the peer performed", peer.homings, TRIALS)
    c.equal("the last controlword (disable voltage)", cws[-1:], [0x00])
    c.equal("power states up to Operation enabled", peer.states[:4],
            ["SWITCH ON DISABLED", "READY TO SWITCH ON", "SWITCHED ON", "OPERATION ENABLED"])
    c.equal("the final power state", peer.state, "SWITCH ON DISABLED")
    c.true("NMT start", 0x01 in peer.nmt_commands, f"NMT commands {peer.nmt_commands}")
    counters = peer.sync_counters
    c.true("SYNCs for the trials", len(counters) >= TRIALS * (SAMPLES + 1), f"{len(counters)}")
    skips = [(a, b) for a, b in zip(counters, counters[1:]) if b != a % 240 + 1]
    c.equal("SYNC counters that did not follow 1..240 cyclically", skips, [])
    c.equal("SYNCs without an RPDO since the previous one",
            sum(1 for n in peer.rpdos_before_sync if n == 0), 0)
    c.equal("TPDOs the peer sent, one per SYNC", peer.tpdos_sent, len(counters))
    c.equal("errors in the peer", peer.errors, [])


def check_log(c, status, log, interface):
    c.equal("akf-ilcd's exit status", status, 0)
    c.true("log names the bus", f"bus: SocketCAN {interface}" in log)
    trials = re.findall(r": trial +([0-9]+)  X ([-+.0-9eEnaif]+) .*", log)
    c.equal("trial lines in the log", [int(t) for t, _ in trials], list(range(TRIALS)))
    c.true("the loop summary", re.search(r"summary: loop [0-9]+ cycles", log) is not None)
    c.true("the run's summary", f"summary: {TRIALS} trials reported, state Finished" in log)
    learned = [line for line in log.splitlines() if re.search(r": trial +0 ", line)]
    if len(trials) == TRIALS and learned and "(not learned)" not in learned[0]:
        mae = [float(m) for _, m in trials]
        # The plant is the model: what trial 0 taught must show in trial 1.
        c.true("learning from the python drive", mae[1] < mae[0], f"MAE {mae}")


def phase(what, t0=time.monotonic()):
    print(f"[{time.monotonic() - t0:6.1f} s] {what}", flush=True)


def run(args, canopen, tmp, refuse=None):
    """akf-ilcd against the peer until it exits: its status and log, and the peer."""
    cfg = write_files(tmp, args.source, args.interface)
    network = interop_env.connect(canopen, args.interface)
    eds = os.path.join(args.source, "config", "eds", "akf-ilc-drive-sim.eds")
    peer = Cia402Peer(canopen, network, eds, NODE, POLE, GAIN, X0, POSITION_STEP, COMMAND_STEP,
                      refuse)
    peer.boot()
    phase("canopen imported, the peer booted; starting akf-ilcd")
    with open(os.path.join(tmp, "akf-ilcd.log"), "w+") as log_file:
        daemon = subprocess.Popen([args.daemon, cfg], stdout=log_file, stderr=subprocess.STDOUT)
        try:
            status = daemon.wait(TIMEOUT)
        except subprocess.TimeoutExpired:
            daemon.kill()
            status = f"still running after {TIMEOUT} s (killed)"
        log_file.seek(0)
        log = log_file.read()
    phase(f"akf-ilcd ended: {status}")
    # The last RPDO (disable voltage) is handled before the peer's record is read.
    wait_until(lambda: peer.state == "SWITCH ON DISABLED", 2.0)
    peer.stop()
    network.disconnect()
    phase("disconnected")
    print(log)
    print(f"peer: {len(peer.writes)} SDO writes, {len(peer.requests)} SDO requests, "
          f"controlwords {[hex(w) for w in peer.controlwords[:8]]}..., states {peer.states[:5]}, "
          f"{len(peer.sync_counters)} SYNC, {peer.tpdos_sent} TPDO, {peer.homings} homings, "
          f"frames {peer.frames}")
    return status, log, peer


def check_refused(c, status, log, peer):
    """The drive refused 0x6065: Fault commissioning naming it, and nothing that moves."""
    c.equal("akf-ilcd's exit status (Fault, on_fault: exit)", status, 3)
    c.true("the fault names node, abort code and object",
           re.search(r"node 5: SDO abort 0x06090030 \(.*\) writing 0x6065:00", log) is not None)
    before = expected_writes()[:[w[:2] for w in expected_writes()].index((0x6065, 0))]
    c.equal("SDO writes the peer's server took", peer.writes, before)
    c.equal("NMT commands and SYNCs on the bus", (peer.nmt_commands, peer.frames["SYNC"]), ([], 0))
    # A node not started takes no PDO (CiA 301); what was sent may only stop a drive.
    c.true("RPDOs (controlword, command) other than quick stop or disable voltage with 0",
           peer.raw_rpdos <= {(0x02, 0), (0x00, 0)}, f"{peer.raw_rpdos}")
    c.equal("the power state", peer.states, ["SWITCH ON DISABLED"])


def main():
    phase("started")
    p = argparse.ArgumentParser()
    p.add_argument("source")
    p.add_argument("daemon")
    p.add_argument("--interface", default="vcan0")
    p.add_argument("--refused-write", action="store_true",
                   help="the drive refuses the write of 0x6065 (following error window)")
    args = p.parse_args()
    canopen = interop_env.import_canopen(args.source)
    interop_env.require_interface(args.interface)
    base = os.environ.get("TEST_TMPDIR") or None
    if base:
        os.makedirs(base, exist_ok=True)
    tmp = tempfile.mkdtemp(prefix="interop-daemon-", dir=base)
    c = Checks()
    if args.refused_write:
        status, log, peer = run(args, canopen, tmp, {(0x6065, 0): 0x06090030})
        check_refused(c, status, log, peer)
    else:
        status, log, peer = run(args, canopen, tmp)
        check_log(c, status, log, args.interface)
        check_peer(c, peer)
    for f in c.failures:
        print(f"FAILED: {f}")
    print("PASSED" if not c.failures else f"{len(c.failures)} checks failed")
    return 0 if not c.failures else 1


if __name__ == "__main__":
    sys.exit(main())
