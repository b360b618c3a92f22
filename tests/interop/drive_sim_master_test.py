#!/usr/bin/env python3
"""python-canopen as the CANopen master of the real akf-ilc-drive-sim over vcan0.

    drive_sim_master_test.py SOURCE_DIR DRIVE_SIM [--interface vcan0]

canopen's RemoteNode, built from the shipped EDS, as SDO client (identity, a segmented upload
and download of the string objects, download and read-back, the abort codes of CiA 301) and
canopen's BaseNode402 as CiA 402 master: the PDO configuration read (and changed) through
canopen's PDO machinery, the power states driven through the periodic RPDO, TPDOs on SYNC
decoded by canopen (statusword, position, the SYNC counter echoed), homing and the plant's
answer to a drive command. Exit status 77 (skip) without python-canopen, python-can or vcan0.
"""

import argparse
import os
import queue
import signal
import subprocess
import sys
import threading
import time
import unittest

import interop_env

ARGS = None
canopen = None
# config/drive-sim.yaml and config/scenarios/paper.yaml: node 2 is axis Y.
IDENTITY = {1: 0x00000A1F, 2: 0x00000402, 3: 0x00010000}
SERIAL_BASE = 0x00001000
Y_NODE, Y_X0_COUNTS, Y_POLE, Y_GAIN = 2, 20000, 0.9608, 0.000980
POSITION_STEP, COMMAND_STEP = 1.0e-6, 1.0e-5
WAIT = 10.0  # s for any one answer: far beyond a VM stall, far below the ctest timeout


def eds():
    return os.path.join(ARGS.source, "config", "eds", "akf-ilc-drive-sim.eds")


class DriveSim:
    """akf-ilc-drive-sim as a separate process, and the boot-ups of its nodes."""

    def __init__(self, network, nodes):
        self.booted = {n.id: threading.Event() for n in nodes}
        for n in nodes:
            n.nmt.add_heartbeat_callback(self._heard(n.id))
        cfg = os.path.join(ARGS.source, "config", "drive-sim.yaml")
        self.out = open(os.path.join(ARGS.tmp, "drive-sim.out"), "w+")
        self.proc = subprocess.Popen([ARGS.drive_sim, cfg, "--interface", ARGS.interface],
                                     stdout=self.out, stderr=subprocess.STDOUT)
        for node_id, e in self.booted.items():
            if not e.wait(WAIT):
                raise AssertionError(f"node {node_id}: no boot-up from akf-ilc-drive-sim "
                                     f"within {WAIT} s")

    def _heard(self, node_id):
        def on_state(state):
            if state == 0:
                self.booted[node_id].set()
        return on_state

    def stop(self):
        self.proc.send_signal(signal.SIGTERM)
        status = self.proc.wait(WAIT)
        self.out.seek(0)
        return status, self.out.read()


def connect():
    return interop_env.connect(canopen, ARGS.interface)


class SdoClient(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.network = connect()
        cls.nodes = {n: cls.network.add_node(n, eds()) for n in (1, 2)}
        for n in cls.nodes.values():
            n.sdo.RESPONSE_TIMEOUT = 2.0
        cls.sim = DriveSim(cls.network, cls.nodes.values())

    @classmethod
    def tearDownClass(cls):
        status, out = cls.sim.stop()
        cls.network.disconnect()
        if status != 0:
            raise AssertionError(f"akf-ilc-drive-sim exited {status}:\n{out}")

    def abort_code(self, fn):
        with self.assertRaises(canopen.SdoAbortedError) as cm:
            fn()
        return cm.exception.code

    def test_identity_and_device_type(self):
        for node_id, node in self.nodes.items():
            identity = node.sdo[0x1018]
            self.assertEqual(identity[0].raw, 4)
            for sub, value in IDENTITY.items():
                self.assertEqual(identity[sub].raw, value, f"node {node_id} 0x1018:{sub:02X}")
            self.assertEqual(identity[4].raw, SERIAL_BASE + node_id)
            self.assertEqual(node.sdo["Device type"].raw, 0x00020192)
            self.assertEqual(node.sdo["Node-ID"].raw, node_id)

    def test_segmented_upload_of_the_device_name(self):
        # 23 bytes: more than an expedited transfer's 4, so segments with the toggle bit.
        raw = self.nodes[1].sdo.upload(0x1008, 0)
        self.assertEqual(raw, b"akf-ilc simulated drive")
        self.assertEqual(self.nodes[2].sdo["Manufacturer device name"].raw,
                         "akf-ilc simulated drive")

    def test_segmented_download_and_read_back_of_the_user_label(self):
        label = self.nodes[1].sdo["User label"]
        label.raw = "written by python-canopen"
        self.assertEqual(label.raw, "written by python-canopen")
        self.assertEqual(self.nodes[1].sdo.upload(0x2100, 0), b"written by python-canopen")
        # The other node's label is its own, still empty: a segmented upload of 0 bytes.
        self.assertEqual(self.nodes[2].sdo.upload(0x2100, 0), b"")
        code = self.abort_code(lambda: setattr(label, "raw", "x" * 33))  # 32 at most
        self.assertEqual(code, 0x06070012)

    def test_download_and_read_back(self):
        node = self.nodes[2]
        node.sdo["Producer heartbeat time"].raw = 250
        self.assertEqual(node.sdo["Producer heartbeat time"].raw, 250)
        node.sdo["Producer heartbeat time"].raw = 100
        node.sdo["Max torque"].raw = 2500
        self.assertEqual(node.sdo["Max torque"].raw, 2500)
        node.sdo["Interpolation time period"]["Interpolation time index"].raw = -4
        self.assertEqual(node.sdo[0x60C2][2].raw, -4)
        node.sdo["Modes of operation"].raw = 0
        self.assertEqual(node.sdo["Modes of operation display"].raw, 0)
        node.sdo["Modes of operation"].raw = -1
        self.assertEqual(node.sdo["Modes of operation display"].raw, -1)

    def test_aborts(self):
        sdo = self.nodes[1].sdo
        cases = [
            ("no object", lambda: sdo.upload(0x1234, 0), 0x06020000),
            ("no sub-index", lambda: sdo.upload(0x1018, 7), 0x06090011),
            ("read-only", lambda: sdo.download(0x1018, 1, b"\x00\x00\x00\x00"), 0x06010002),
            ("constant", lambda: sdo.download(0x1000, 0, b"\x92\x01\x02\x00"), 0x06010002),
            ("too long", lambda: sdo.download(0x1017, 0, b"\x01\x00\x00\x00"), 0x06070012),
            ("too short", lambda: sdo.download(0x6065, 0, b"\x01\x00"), 0x06070013),
            ("too high", lambda: sdo.download(0x6072, 0, (3001).to_bytes(2, "little")),
             0x06090031),
            ("no such mode", lambda: sdo.download(0x6060, 0, b"\x05"), 0x06090030),
            # CiA 301: a mapping changes only while its PDO is invalid.
            ("mapping of a valid PDO", lambda: sdo.download(0x1A00, 0, b"\x00"), 0x08000022),
        ]
        for what, fn, expected in cases:
            with self.subTest(what):
                self.assertEqual(f"0x{self.abort_code(fn):08X}", f"0x{expected:08X}")
        # The server is still in step after every abort.
        self.assertEqual(sdo[0x1018][1].raw, IDENTITY[1])


class PdoAndPowerStates(unittest.TestCase):
    def setUp(self):
        self.network = connect()
        self.node = canopen.BaseNode402(Y_NODE, eds())
        self.network.add_node(self.node)
        self.node.sdo.RESPONSE_TIMEOUT = 2.0
        # canopen's defaults (0.4 s a step) assume a punctual bus; a VM stalls for tens of ms.
        self.node.TIMEOUT_SWITCH_STATE_SINGLE = WAIT
        self.node.TIMEOUT_SWITCH_STATE_FINAL = 3 * WAIT
        self.node.TIMEOUT_CHECK_TPDO = WAIT
        self.sim = DriveSim(self.network, [self.node])
        self.tpdos = queue.Queue()

    def tearDown(self):
        self.network.sync.stop()
        self.node.rpdo[1].stop()
        status, out = self.sim.stop()
        self.network.disconnect()
        self.assertEqual(status, 0, out)

    def mapped(self, pdo):
        return [(v.index, v.subindex, v.length) for v in pdo]

    def record(self, pdo):
        values = {v.index: v.raw for v in pdo}
        self.tpdos.put((len(pdo.data), values))

    def next_tpdo(self, predicate, what):
        end = time.monotonic() + WAIT
        while time.monotonic() < end:
            try:
                size, values = self.tpdos.get(timeout=max(0.0, end - time.monotonic()))
            except queue.Empty:
                break
            if predicate(values):
                return size, values
        self.fail(f"no TPDO1 with {what} within {WAIT} s")

    def test_pdo_mapping_power_states_and_samples(self):
        node = self.node
        node.tpdo.read()  # 0x1800/0x1A00 by SDO
        node.rpdo.read()
        tpdo, rpdo = node.tpdo[1], node.rpdo[1]
        self.assertEqual((tpdo.cob_id, tpdo.enabled, tpdo.trans_type), (0x182, True, 1))
        self.assertEqual(self.mapped(tpdo), [(0x6041, 0, 16), (0x6064, 0, 32), (0x2001, 0, 8)])
        self.assertEqual((rpdo.cob_id, rpdo.enabled, rpdo.trans_type), (0x202, True, 1))
        self.assertEqual(self.mapped(rpdo), [(0x6040, 0, 16), (0x2000, 0, 32)])

        # canopen's save(): COB-ID invalid, mapping emptied, filled, counted, valid again.
        tpdo.clear()
        tpdo.add_variable(0x6041)
        tpdo.add_variable(0x6064)
        tpdo.save()
        self.assertEqual(node.sdo[0x1A00][0].raw, 2)
        self.assertEqual(node.sdo[0x1A00][2].raw, 0x60640020)
        tpdo.add_variable(0x2001)
        tpdo.save()
        node.setup_402_state_machine(read_pdos=True)
        self.assertEqual(self.mapped(node.tpdo[1]),
                         [(0x6041, 0, 16), (0x6064, 0, 32), (0x2001, 0, 8)])
        tpdo = node.tpdo[1]
        tpdo.add_callback(self.record)

        node.nmt.state = "OPERATIONAL"
        rpdo = node.rpdo[1]
        rpdo[0x6040].raw = 0
        rpdo[0x2000].raw = 0
        rpdo.start(0.01)
        self.network.sync.start(0.01)
        self.next_tpdo(lambda v: True, "anything")
        seen = []
        tpdo.add_callback(lambda p: seen.append(node.state) if not seen or
                          seen[-1] != node.state else None)
        node.state = "OPERATION ENABLED"
        self.assertEqual(node.state, "OPERATION ENABLED")
        for s in ("READY TO SWITCH ON", "SWITCHED ON", "OPERATION ENABLED"):
            self.assertIn(s, seen)
        self.assertLess(seen.index("READY TO SWITCH ON"), seen.index("SWITCHED ON"))
        self.assertLess(seen.index("SWITCHED ON"), seen.index("OPERATION ENABLED"))

        # Homing: a rising edge of controlword bit 4; statusword bit 12 then reads homed.
        node.controlword = 0x1F
        _, homed = self.next_tpdo(lambda v: v[0x6041] & 0x1000, "statusword bit 12 (homed)")
        self.network.sync.stop()
        self.assertLess(abs(homed[0x6064] - Y_X0_COUNTS), 50, homed)
        self.sync_steps(rpdo)

        self.network.sync.start(0.01)  # canopen's state machine waits for the TPDO of each step
        node.state = "SWITCH ON DISABLED"
        self.assertEqual(node.state, "SWITCH ON DISABLED")

    def sync_steps(self, rpdo):
        """SYNC with counters: each TPDO1 echoes its SYNC and is one step of the plant."""
        rpdo.stop()  # from here one RPDO at a time, each ahead of the SYNC it is for
        u_counts = 100000  # u = 1.0 command units
        rpdo[0x2000].raw = u_counts
        rpdo.transmit()
        # The drive takes frames in order: once SYNC 240 is answered, nothing older is pending.
        self.network.sync.transmit(240)
        _, v = self.next_tpdo(lambda v: v[0x2001] == 240, "0x2001 = 240")
        previous = v[0x6064]
        for count in range(1, 9):
            self.network.sync.transmit(count)
            size, v = self.next_tpdo(lambda v, c=count: v[0x2001] == c, f"0x2001 = {count}")
            self.assertEqual(size, 7)
            expected = (Y_POLE * previous * POSITION_STEP +
                        Y_GAIN * u_counts * COMMAND_STEP) / POSITION_STEP
            self.assertLess(abs(v[0x6064] - expected), 50,
                            f"SYNC {count}: {v[0x6064]} counts, the plant says {expected:.0f}")
            previous = v[0x6064]
        rpdo.start(0.01)

    def drain(self):
        while not self.tpdos.empty():
            self.tpdos.get_nowait()


def main():
    global ARGS, canopen
    p = argparse.ArgumentParser()
    p.add_argument("source")
    p.add_argument("drive_sim")
    p.add_argument("--interface", default="vcan0")
    ARGS = p.parse_args()
    canopen = interop_env.import_canopen(ARGS.source)
    interop_env.require_interface(ARGS.interface)
    ARGS.tmp = os.environ.get("TEST_TMPDIR") or os.getcwd()
    os.makedirs(ARGS.tmp, exist_ok=True)
    result = unittest.main(argv=[sys.argv[0], "-v"], exit=False).result
    return 0 if result.wasSuccessful() else 1


if __name__ == "__main__":
    sys.exit(main())
