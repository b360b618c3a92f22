"""A CiA 402 drive written for the interop tests on python-canopen's LocalNode.

The object dictionary and SDO server are canopen's LocalNode, built from the shipped EDS; canopen
sends the boot-up and the heartbeat (at the producer time 0x1017 the master writes). This file
adds what canopen leaves to the application, as CiA 301/402 describe it and nothing of akf-ilc's
own code: the PDOs as the master configured them (read from the node's dictionary at NMT start),
the power state machine driven by the controlword of the RPDO, homing (controlword bit 4, rising
edge; statusword bit 12), one step of a first-order plant per SYNC, answered with the TPDO in its
configured mapping (the SYNC counter echoed where 0x2001 is mapped), modes of operation (0x6061
follows 0x6060); a write it is told to refuse is aborted. It records what it was sent: every
SDO request on the wire, every completed write, the controlwords, the RPDOs between SYNCs.
"""

import struct
import threading
import time

# Statusword per state (CiA 402 table 30); bit 9 remote, bit 4 voltage enabled where it is.
STATUSWORD = {
    "SWITCH ON DISABLED": 0x0040,
    "READY TO SWITCH ON": 0x0021,
    "SWITCHED ON": 0x0033,
    "OPERATION ENABLED": 0x0037,
    "QUICK STOP ACTIVE": 0x0017,
    "FAULT": 0x0008,
}
REMOTE, HOMED = 0x0200, 0x1000


def next_state(state, cw, previous_cw):
    """CiA 402 device control commands (table 28) and the transitions they trigger."""
    if state == "FAULT":
        return "SWITCH ON DISABLED" if cw & 0x80 and not previous_cw & 0x80 else state  # 15
    if cw & 0x80:
        return state  # fault reset outside Fault: nothing
    if cw & 0x02 == 0:  # disable voltage: 7, 9, 10, 12
        return "SWITCH ON DISABLED"
    if cw & 0x04 == 0:  # quick stop: 7, 10 to Switch on disabled, 11 to Quick stop active
        return "QUICK STOP ACTIVE" if state == "OPERATION ENABLED" else "SWITCH ON DISABLED"
    if cw & 0x01 == 0:  # shutdown: 2, 6, 8
        return "READY TO SWITCH ON" if state != "QUICK STOP ACTIVE" else state
    if cw & 0x08 == 0:  # switch on: 3; disable operation: 5
        return {"READY TO SWITCH ON": "SWITCHED ON",
                "OPERATION ENABLED": "SWITCHED ON"}.get(state, state)
    # enable operation: 4 (3 + 4 from Ready to switch on), 16 from Quick stop active
    if state in ("READY TO SWITCH ON", "SWITCHED ON", "QUICK STOP ACTIVE"):
        return "OPERATION ENABLED"
    return state


class Cia402Peer:
    def __init__(self, canopen, network, eds, node_id, pole, gain, x0, position_step,
                 command_step, refuse=None):
        self.canopen = canopen
        self.network = network
        self.node = canopen.LocalNode(node_id, eds)
        network.add_node(self.node)
        self.plant = (pole, gain, x0, position_step, command_step)
        self.refuse = refuse or {}  # (index, subindex): the abort code a write of it gets
        self.lock = threading.Lock()
        self.state = "SWITCH ON DISABLED"
        self.controlword = 0
        self.command = 0
        self.x = x0
        self.homed = False
        self.y0_pending = False
        self.counter = 0
        self.pdo_ready = False
        # The record.
        self.requests = []  # (ccs, index, subindex) of every SDO initiate request
        self.writes = []  # (index, subindex, value) of every completed download
        self.controlwords = []  # each controlword that differed from the one before
        self.states = [self.state]
        self.nmt_commands = []
        self.sync_counters = []
        self.rpdos_before_sync = []  # RPDOs received since the previous SYNC, per SYNC
        self.rpdos_since_sync = 0
        self.tpdos_sent = 0
        self.frames = {"SYNC": 0, "RPDO": 0}  # on the bus, in any NMT state
        self.raw_rpdos = set()  # their first 6 bytes as (controlword, drive command)
        self.homings = 0
        self.errors = []
        self.node.add_write_callback(self.on_write)
        self.node.add_read_callback(self.on_read)
        network.subscribe(0x600 + node_id, self.on_sdo_request)
        network.subscribe(0x000, self.on_nmt)
        network.subscribe(0x080, self.on_sync)
        network.subscribe(0x200 + node_id, self.on_rpdo_frame)

    def boot(self):
        """Boot-up (NMT Initialising), then Pre-operational, where canopen starts the heartbeat."""
        self.node.nmt.state = "INITIALISING"
        self.node.nmt.state = "PRE-OPERATIONAL"

    def stop(self):
        self.node.nmt.stop_heartbeat()

    # --- SDO ---------------------------------------------------------------------------------
    def on_sdo_request(self, can_id, data, timestamp):
        ccs = data[0] >> 5
        if ccs in (1, 2):  # initiate download / upload
            _, index, sub = struct.unpack_from("<BHB", data)
            with self.lock:
                self.requests.append((ccs, index, sub))

    def on_write(self, index, subindex, od, data, **kwargs):
        value = od.decode_raw(data) if od.data_type in self.canopen.objectdictionary.NUMBER_TYPES \
            else bytes(data)
        if (index, subindex) in self.refuse:
            raise self.canopen.SdoAbortedError(self.refuse[(index, subindex)])
        if isinstance(value, int):
            # The EDS's limits hold for an SDO write too (CiA 301 abort codes).
            if od.max is not None and value > od.max:
                raise self.canopen.SdoAbortedError(0x06090031)
            if od.min is not None and value < od.min:
                raise self.canopen.SdoAbortedError(0x06090032)
        with self.lock:
            self.writes.append((index, subindex, value))
        if index == 0x6060:  # the mode written is the mode running
            self.node.data_store.setdefault(0x6061, {})[0] = bytes(data)

    def on_read(self, index, subindex, od, **kwargs):
        live = {0x6041: self.statusword, 0x6064: self.position, 0x6040: lambda: self.controlword,
                0x2001: lambda: self.counter}
        return live[index]() if index in live and subindex == 0 else None

    # --- NMT, PDOs ---------------------------------------------------------------------------
    def on_nmt(self, can_id, data, timestamp):
        cmd, node = data[0], data[1]
        if node not in (0, self.node.id):
            return
        with self.lock:
            self.nmt_commands.append(cmd)
        # canopen's NmtSlave (subscribed first) has set the state already.
        if self.node.nmt.state == "OPERATIONAL" and not self.pdo_ready:
            # The PDOs as the master configured them by SDO: read from this node's dictionary.
            self.node.rpdo.read()
            self.node.tpdo.read()
            self.node.rpdo[1].add_callback(self.on_rpdo)
            self.pdo_ready = True

    def on_rpdo_frame(self, can_id, data, timestamp):
        with self.lock:
            self.frames["RPDO"] += 1
            if len(data) >= 6:
                self.raw_rpdos.add(struct.unpack_from("<Hi", data))

    def on_rpdo(self, pdo):
        values = {v.index: v.raw for v in pdo}
        with self.lock:
            self.rpdos_since_sync += 1
            cw = values.get(0x6040, self.controlword)
            for command in (0x607A, 0x2000):  # target position (csp), drive command (raw)
                if command in values:
                    self.command = values[command]
            if cw != self.controlword or not self.controlwords:
                self.controlwords.append(cw)
            previous, self.controlword = self.controlword, cw
            state = next_state(self.state, cw, previous)
            if state == "QUICK STOP ACTIVE":
                state = "SWITCH ON DISABLED"  # the quick stop ramp ends at once (transition 12)
                self.states.append("QUICK STOP ACTIVE")
            if state != self.state:
                self.state = state
                self.states.append(state)
            if state != "OPERATION ENABLED":
                self.homed = False
            elif cw & 0x10 and not previous & 0x10:
                self.home()

    def home(self):
        self.x = self.plant[2]
        self.homed = True
        self.y0_pending = True  # the next SYNC reports y(0)
        self.command = 0  # the homing frame's command is not a sample's
        self.homings += 1

    def statusword(self):
        return STATUSWORD[self.state] | REMOTE | (HOMED if self.homed else 0)

    def position(self):
        return int(round(self.x / self.plant[3]))

    def on_sync(self, can_id, data, timestamp):
        with self.lock:
            self.frames["SYNC"] += 1
        if self.node.nmt.state != "OPERATIONAL" or not self.pdo_ready:
            return
        with self.lock:
            self.counter = data[0] if len(data) else 0
            self.sync_counters.append(self.counter)
            self.rpdos_before_sync.append(self.rpdos_since_sync)
            self.rpdos_since_sync = 0
            if self.state == "OPERATION ENABLED" and self.homed:
                if self.y0_pending:
                    self.y0_pending = False
                else:
                    pole, gain, _, _, command_step = self.plant
                    self.x = pole * self.x + gain * self.command * command_step
            values = {0x6041: self.statusword(), 0x6064: self.position(), 0x2001: self.counter,
                      0x6040: self.controlword}
        tpdo = self.node.tpdo[1]
        if not tpdo.enabled:
            return
        try:
            for v in tpdo:
                v.raw = values[v.index]
            tpdo.transmit()
            self.tpdos_sent += 1
        except Exception as e:  # recorded for the test; the notifier thread must go on
            self.errors.append(f"TPDO at SYNC {self.counter}: {e!r}")


def wait_until(predicate, timeout, step=0.01):
    end = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > end:
            return predicate()
        time.sleep(step)
    return True
