# akf-ilc-drive-sim: simulated CANopen CiA 402 axis drives emulating the paper's plant.
interface: vcan0
scenario: scenarios/paper.yaml   # plant, noise and variation of each axis (relative to this file)
# seed: 1                        # default: the scenario's
heartbeat_period: 0.1            # s, heartbeat producer 0x1017 at power-on (akf-ilcd writes its own)
identity:                        # 0x1018 of every node (config/eds/akf-ilc-drive-sim.eds says the same)
  vendor_id: 0x00000A1F
  product_code: 0x00000402
  revision: 0x00010000
  serial_base: 0x00001000        # serial number = serial_base + node id
first_trial: 0                   # trial index of the first homing
axes:
  - name: X                      # an axis of the scenario
    node: 1                      # CANopen node id
    position_step: 1.0e-6        # metres per encoder count (0x6064)
    command_step: 1.0e-5         # drive-command units per count (0x2000)
    # software_limits: [-0.1, 0.5] # m; 0x607D min, max at power-on (default: none, both 0)
  - name: Y
    node: 2
    position_step: 1.0e-6
    command_step: 1.0e-5
faults:                          # fault injection, all off by default
  drop_fraction: 0               # of the frames the drives send
  delay_syncs: 0                 # TPDO1 this many SYNC periods late
  heartbeat_stop_after: 0        # s; 0: never
  heartbeat_stop: {trial: -1, sample: 0}  # from this trial's sample on; -1: never
  silent_after: 0                # s: send nothing more; 0: never
  emcy: {trial: -1, sample: 100, node: 1, code: 0x7305}
  glitch: {trial: -1, sample: 50, node: 1, value: 2147483647}
  sdo: []                        # per object: {kind: no_answer | abort | wrong_value, node, index, subindex, value}
